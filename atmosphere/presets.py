"""Atmosphere presets and TOML files.

Presets are data: each is a TOML file in ``atmosphere/presets/`` and loads exactly
like a user's file. ``load_atmosphere`` takes a preset name or a path.
"""

import os
import tomllib
from dataclasses import replace
from pathlib import Path

import tomli_w

from skyref.atmosphere.aerosol import TurbidityAerosol
from skyref.atmosphere.atmosphere import Atmosphere
from skyref.errors import InputError
from skyref.files import atomic_output

#: The folder of the shipped presets, one TOML file each.
PRESET_DIR = Path(__file__).parent / "presets"


def preset_names() -> list[str]:
    """Names of the shipped presets, sorted.

    Returns
    -------
    list of str
        The file stems of ``PRESET_DIR``'s TOML files.
    """
    return sorted(p.stem for p in PRESET_DIR.glob("*.toml"))


def atmosphere_from_toml(text: str, source: str = "<string>") -> Atmosphere:
    """Atmosphere parsed from TOML text.

    Parameters
    ----------
    text : str
        The TOML document, in ``Atmosphere.to_dict``'s layout.
    source : str
        Where the text came from (a preset name or a path), for error messages.

    Returns
    -------
    Atmosphere
        The atmosphere.

    Raises
    ------
    InputError
        If the TOML is malformed or a table, key or value is invalid.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise InputError("atmosphere", source, f"malformed TOML ({error})") from None
    return Atmosphere.from_dict(data)


def atmosphere_to_toml(atmosphere: Atmosphere) -> str:
    """TOML text of an atmosphere; ``atmosphere_from_toml`` reads it back unchanged.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.

    Returns
    -------
    str
        The TOML document.
    """
    return tomli_w.dumps(atmosphere.to_dict())


def save_atmosphere(atmosphere: Atmosphere, path: str | os.PathLike) -> None:
    """Write an atmosphere as TOML, atomically (temporary file, then rename).

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    path : str or os.PathLike
        The file to write; replaced if it exists.
    """
    with atomic_output(path, ".tmp") as temporary:
        temporary.write_text(atmosphere_to_toml(atmosphere))


def with_turbidity(atmosphere: Atmosphere, turbidity: float) -> Atmosphere:
    """Atmosphere with every turbidity-driven aerosol set to a turbidity.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    turbidity : float
        Preetham 1999's turbidity T, dimensionless, ≥ 1.

    Returns
    -------
    Atmosphere
        A copy whose ``TurbidityAerosol`` coefficients have turbidity T; the rest unchanged.

    Raises
    ------
    InputError
        If the atmosphere has no turbidity-driven aerosol, or T < 1.
    """
    aerosols = [c for c in atmosphere.constituents if isinstance(c.scattering, TurbidityAerosol)]
    if not aerosols:
        raise InputError("turbidity", turbidity,
                         f"atmosphere {atmosphere.name!r} has no turbidity-driven aerosol")
    constituents = tuple(
        replace(c, scattering=replace(c.scattering, turbidity=turbidity)) if c in aerosols else c
        for c in atmosphere.constituents)
    return replace(atmosphere, constituents=constituents)


def load_atmosphere(spec: str | os.PathLike, turbidity: float | None = None) -> Atmosphere:
    """Atmosphere from a preset name or a TOML file, optionally with its turbidity changed.

    Parameters
    ----------
    spec : str or os.PathLike
        A preset name (``skyref presets`` lists them) or the path of a ``.toml`` file.
    turbidity : float or None
        If given, Preetham's turbidity T (dimensionless, ≥ 1) for every turbidity-driven aerosol
        (``with_turbidity``).

    Returns
    -------
    Atmosphere
        The atmosphere.

    Raises
    ------
    InputError
        If ``spec`` is neither a preset nor an existing ``.toml`` file, the file is invalid, or
        a turbidity is given for an atmosphere without a turbidity-driven aerosol.
    """
    spec = str(spec)
    if spec in preset_names():
        path = PRESET_DIR / f"{spec}.toml"
    elif spec.endswith(".toml"):
        path = Path(spec)
        if not path.is_file():
            raise InputError("atmosphere", spec, "no such file")
    else:
        raise InputError("atmosphere", spec, f"unknown preset (presets: {', '.join(preset_names())})")
    atmosphere = atmosphere_from_toml(path.read_text(), source=spec)
    return atmosphere if turbidity is None else with_turbidity(atmosphere, turbidity)
