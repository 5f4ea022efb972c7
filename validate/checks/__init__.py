"""The checks of ``skyref validate``: the reference against computations nobody here wrote.

One module per check, each a function ``check(variant) -> CheckResult`` (``result``):
``optical_depth`` (the float64 optical depths vs ``scipy.integrate.quad``), ``transmittance``
(the fast integrator's transmittance vs those), ``rayleigh`` (``earth-physical`` vs Bodhaine
et al. 1999), ``plane_parallel`` (the fast integrator vs the successive-orders solver of
``validate.plane_parallel`` on a homogeneous slab), ``plane_parallel_aerosol`` (the same with
earth-bruneton's exponential Rayleigh + HG aerosol + ozone profiles, solved on many layers,
``validate.stratified_slab``), ``coulson`` (the polarised fast integrator vs the corrected
Coulson, Dave & Sekera tables, ``validate.coulson_tables``), ``clear_sky`` (horizontal irradiance
of a spectral render vs pvlib's SPECTRL2, ``validate.spectrl2``), ``integrators`` (the fast
integrator vs Mitsuba's ``volpathmis``, per-pixel χ²) and ``hard_skies`` (the same χ² pooled over
haze, twilight and Mars skies). ``run_checks`` runs them in that order; ``write_validation`` writes
``validation.json`` (layout in docs/CONTRACT.md), ``read_validation`` reads it back.
"""

import json
from collections.abc import Callable
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

from skyref.errors import InputError
from skyref.files import write_json
from skyref.validate.checks import (clear_sky, coulson, hard_skies, integrators, optical_depth, plane_parallel,
                                    plane_parallel_aerosol, rayleigh, transmittance)
from skyref.validate.checks.result import VARIANTS, Check, CheckResult, timed

CHECKS: tuple[Check, ...] = (optical_depth.check, transmittance.check, rayleigh.check, plane_parallel.check,
                              plane_parallel_aerosol.check, coulson.check, clear_sky.check, integrators.check,
                              hard_skies.check)


def run_checks(variant: str, progress: Callable[[CheckResult], None] | None = None) -> list[CheckResult]:
    """Run ``CHECKS`` for ``variant``, in order.

    Parameters
    ----------
    variant : str
        "quick" or "full".
    progress : callable, optional
        Called with each ``CheckResult`` as it comes.

    Returns
    -------
    list of CheckResult
        One per check of ``CHECKS``, each with its wall-clock seconds.

    Raises
    ------
    InputError
        If ``variant`` is not one of ``VARIANTS``.
    """
    if variant not in VARIANTS:
        raise InputError("variant", variant, f"must be one of {', '.join(VARIANTS)}")
    results = []
    for check in CHECKS:
        results.append(timed(check, variant))
        if progress:
            progress(results[-1])
    return results


def _versions() -> dict[str, str]:
    """Installed version of each package the checks depend on, "unknown" where not found."""
    found = {}
    for package in ("skyref", "mitsuba", "drjit", "numpy", "scipy", "pvlib"):
        try:
            found[package] = version(package)
        except PackageNotFoundError:
            found[package] = "unknown"
    return found


def validation_json(variant: str, results: list[CheckResult]) -> dict[str, Any]:
    """The ``validation.json`` document of a run.

    Parameters
    ----------
    variant : str
        "quick" or "full".
    results : list of CheckResult
        The run's results.

    Returns
    -------
    dict
        {"variant", "passed" (all checks passed), "seconds" (total wall-clock s), "versions", "checks"
        (each ``CheckResult.to_json``)}, JSON-ready.
    """
    return {"variant": variant, "passed": all(r.passed for r in results),
            "seconds": sum(r.seconds for r in results), "versions": _versions(),
            "checks": [r.to_json() for r in results]}


#: The keys ``read_validation`` needs, of the document and of each check.
DOCUMENT_KEYS = ("variant", "passed", "checks")
CHECK_KEYS = ("name", "figure_name", "figure", "tolerance", "passed", "seconds")


def read_validation(path: str | Path) -> dict[str, Any]:
    """A ``validation.json`` document, read back and checked.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    dict
        The document.

    Raises
    ------
    InputError
        If it is missing, not JSON or lacks a key of ``DOCUMENT_KEYS`` or, in a check, of ``CHECK_KEYS``.
    """
    try:
        document = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise InputError("validation", str(path), f"is not a readable validation.json ({error})") from None
    checks = document.get("checks") if isinstance(document, dict) else None
    if (not isinstance(checks, list) or any(k not in document for k in DOCUMENT_KEYS)
            or not all(isinstance(c, dict) and all(k in c for k in CHECK_KEYS) for c in checks)):
        raise InputError("validation", str(path), "is not a validation.json of skyref validate (docs/CONTRACT.md)")
    return document


def write_validation(path: str | Path, variant: str, results: list[CheckResult]) -> Path:
    """Write ``validation_json`` to ``path`` atomically (``skyref.files.write_json``).

    Parameters
    ----------
    path : str or Path
        The file to write.
    variant : str
        "quick" or "full".
    results : list of CheckResult
        The run's results.

    Returns
    -------
    Path
        ``path``.
    """
    write_json(path, validation_json(variant, results))
    return Path(path)
