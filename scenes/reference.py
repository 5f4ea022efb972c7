r"""The reference EXR file (docs/CONTRACT.md, "Reference EXR"): write it, read it back.

One part, scanline, ZIP compression (lossless), every channel FLOAT (float32):

- ``R``, ``G``, ``B``: radiance in the mode's units (``scenes.case.UNITS``; the
  README's "Physics API"); ``stderr.R``, ``stderr.G``, ``stderr.B``: per-pixel standard error of
  the mean, same units.
- any extra channel by name, e.g. ``X``, ``Y``, ``Z`` (spectral mode) or
  ``depth.Z`` (metres, +inf for sky), ``transmittance.R``, ``surface.R``,
  ``inscatter.R`` (aerial references).

Values must be finite, except ``depth.Z``, which may be +inf. Standard errors
must be >= 0.

The header attribute ``skyref`` (a string) holds ``json.dumps(metadata)``: a
dict with at least the ``case`` and ``render`` dicts. The JSON is ASCII
(non-ASCII text is written as ``\uXXXX`` escapes) and NaN/±inf in the metadata
are written as the tokens ``NaN``/``Infinity``/``-Infinity``, which Python's
``json`` (and most lenient JSON readers) read back, but strict JSON parsers
reject.
"""

import io
import json
import os
import sys
import tempfile
from collections.abc import Iterator, Mapping
from contextlib import contextmanager, redirect_stderr, redirect_stdout
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import OpenEXR

from skyref.errors import InputError, one_line
from skyref.files import atomic_output

#: The radiance channels, in the mode's units.
RADIANCE_CHANNELS = ("R", "G", "B")
#: Their per-pixel standard errors of the mean, same units.
STDERR_CHANNELS = ("stderr.R", "stderr.G", "stderr.B")
#: The channels that may hold +inf (the depth of a sky pixel and its standard error).
INFINITE_CHANNELS = frozenset({"depth.Z", "stderr.depth.Z"})
#: The header attribute that holds the metadata's JSON.
HEADER_ATTRIBUTE = "skyref"


@dataclass(frozen=True, eq=False)
class Reference:
    """A reference image read back from its EXR file. Arrays are float32 and read-only.

    Attributes
    ----------
    path : Path
        The EXR file.
    radiance : numpy.ndarray
        Radiance in the mode's units, shape (H, W, 3).
    stderr : numpy.ndarray
        Its per-pixel standard error of the mean, same units and shape.
    channels : Mapping of str to numpy.ndarray
        Every other channel by name, each shape (H, W).
    metadata : dict of str to Any
        The whole ``skyref`` header; ``case`` and ``render`` are its two required parts.
    """

    path: Path
    radiance: np.ndarray
    stderr: np.ndarray
    channels: Mapping[str, np.ndarray]
    metadata: dict[str, Any]

    @property
    def case(self) -> dict[str, Any]:
        """The Case the reference was rendered from (atmosphere, sun, observer, view, mode, units)."""
        return self.metadata["case"]

    @property
    def render(self) -> dict[str, Any]:
        """The render record (integrator, spp, passes, seed, max_depth, seconds, versions)."""
        return self.metadata["render"]


def write_reference(path: str | os.PathLike, radiance: np.ndarray, stderr: np.ndarray,
                    metadata: dict[str, Any],
                    extra_channels: Mapping[str, np.ndarray] | None = None) -> None:
    """Write a reference EXR atomically.

    A temporary file in the target's folder, then a rename, so the target is either the old file
    or the whole new one. Every array is stored as float32.

    Parameters
    ----------
    path : str or os.PathLike
        The EXR to write.
    radiance : numpy.ndarray
        Radiance in the mode's units, finite, shape (H, W, 3), H, W ≥ 1.
    stderr : numpy.ndarray
        Its standard error, same units and shape, ≥ 0.
    metadata : dict of str to Any
        JSON-serialisable, holding the dicts ``case`` and ``render``.
    extra_channels : Mapping of str to numpy.ndarray, optional
        More channels by (new, non-empty) name, each finite (``depth.Z``: +inf allowed), shape (H, W).

    Raises
    ------
    InputError
        If an array has the wrong shape or values, a channel name is taken, or the metadata is
        not such a dict.
    """
    path = Path(path)
    image = _array("radiance", radiance, _image_shape(radiance))
    errors = _array("stderr", stderr, image.shape)
    if (errors < 0).any():
        raise InputError("stderr", float(errors.min()), "must be >= 0")
    channels = dict(zip(RADIANCE_CHANNELS, np.moveaxis(image, 2, 0)))
    channels |= dict(zip(STDERR_CHANNELS, np.moveaxis(errors, 2, 0)))
    channels |= _extra_arrays(extra_channels or {}, image.shape[:2])
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage,
              HEADER_ATTRIBUTE: _metadata_json(metadata)}
    exr = OpenEXR.File(header, {name: np.ascontiguousarray(a) for name, a in channels.items()})
    with atomic_output(path, ".exr") as temporary:
        exr.write(str(temporary))


@contextmanager
def _native_output_kept(kept: list[str]) -> Iterator[None]:
    """Inside the block, what OpenEXR writes on a damaged file goes to ``kept`` instead of the terminal.

    Its warnings come from native code on file descriptor 2 and from its Python binding on
    ``sys.stdout``; the text is appended on leaving, native first, so that the error about the file
    stays one line.
    """
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
    saved = [os.dup(1), os.dup(2)]
    python = io.StringIO()
    with tempfile.TemporaryFile() as sink:
        try:
            os.dup2(sink.fileno(), 1)
            os.dup2(sink.fileno(), 2)
            with redirect_stdout(python), redirect_stderr(python):
                yield
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)
            sink.seek(0)
            kept.append(sink.read().decode(errors="replace") + python.getvalue())


def read_exr(path: str | os.PathLike, field: str) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The channels and header of a one-part OpenEXR file.

    The one reader of every EXR skyref is given (references, engine images).

    Parameters
    ----------
    path : str or os.PathLike
        The EXR file.
    field : str
        The name the error message gives the file (e.g. "reference").

    Returns
    -------
    tuple
        (channel name → pixels, shape (H, W); the header dict).

    Raises
    ------
    InputError
        Naming ``field`` and the file when it is missing, not an OpenEXR file, truncated,
        of more than one part or otherwise unreadable.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(field, str(path), "no such file")
    if not OpenEXR.isOpenExrFile(str(path)):
        raise InputError(field, str(path), "not an OpenEXR file")
    native: list[str] = []
    try:
        with _native_output_kept(native):
            exr = OpenEXR.File(str(path), separate_channels=True)
            parts = len(exr.parts)
            pixels = exr.channels() if parts == 1 else {}
            header = exr.header() if parts == 1 else {}
    except (RuntimeError, ValueError) as error:
        raise InputError(field, str(path), f"unreadable OpenEXR file ({one_line(error, 150)})") from None
    if parts == 0:
        detail = one_line(native[0].replace(f"{path}: ", ""), 150) if native and native[0].strip() else \
            "no readable part"
        raise InputError(field, str(path), f"truncated or damaged OpenEXR file ({detail})")
    if parts != 1:
        raise InputError(field, str(path), f"has {parts} parts, must have one")
    return {name: channel.pixels for name, channel in pixels.items()}, header


def read_reference(path: str | os.PathLike) -> Reference:
    """Read a reference EXR written by :func:`write_reference`.

    Parameters
    ----------
    path : str or os.PathLike
        The EXR file.

    Returns
    -------
    Reference
        Its arrays (float32, read-only) and metadata.

    Raises
    ------
    InputError
        If the file is unreadable, lacks a radiance or standard-error channel, or its ``skyref``
        header is missing or malformed.
    """
    path = Path(path)
    channels, header = read_exr(path, "reference")
    pixels = {name: _read_only(values) for name, values in channels.items()}
    missing = [name for name in RADIANCE_CHANNELS + STDERR_CHANNELS if name not in pixels]
    if missing:
        raise InputError("reference", str(path), f"lacks the channels {', '.join(missing)}")
    return Reference(
        path=path,
        radiance=_read_only(np.stack([pixels.pop(name) for name in RADIANCE_CHANNELS], axis=2)),
        stderr=_read_only(np.stack([pixels.pop(name) for name in STDERR_CHANNELS], axis=2)),
        channels=MappingProxyType(pixels),
        metadata=_metadata_from_header(header, path),
    )


def _image_shape(radiance: Any) -> tuple[int, int, int]:
    """The (H, W, 3) shape of the radiance, checked: three channels, H, W >= 1."""
    try:
        shape = np.shape(radiance)
    except ValueError:
        raise InputError("radiance", type(radiance).__name__, "must be an array of numbers") from None
    if len(shape) != 3 or shape[2] != 3 or 0 in shape:
        raise InputError("radiance", shape, "must have shape (H, W, 3) with H, W >= 1")
    return shape


def _array(field: str, values: Any, shape: tuple[int, ...], *, plus_inf: bool = False) -> np.ndarray:
    """``values`` as a float32 array of ``shape``, finite after the cast to float32.

    +inf is also allowed where ``plus_inf``.
    """
    try:
        with np.errstate(over="ignore"):
            array = np.asarray(values, dtype=np.float32)
    except (TypeError, ValueError):
        raise InputError(field, type(values).__name__, "must be an array of numbers") from None
    if array.shape != shape:
        raise InputError(field, array.shape, f"must have shape {shape}")
    allowed = ~np.isnan(array) & (array > -np.inf) if plus_inf else np.isfinite(array)
    if not allowed.all():
        reason = "must not be NaN or -inf" if plus_inf else "must be finite (in float32's range)"
        raise InputError(field, float(array[~allowed][0]), reason)
    return array


def _extra_arrays(extra: Mapping[str, Any], shape: tuple[int, int]) -> dict[str, np.ndarray]:
    """The extra channels as checked float32 (H, W) arrays; only ``depth.Z`` may hold +inf."""
    arrays = {}
    for name, values in extra.items():
        if not isinstance(name, str) or not name or name in RADIANCE_CHANNELS + STDERR_CHANNELS:
            raise InputError("extra_channels", name, "must be a new, non-empty channel name")
        arrays[name] = _array(f"extra_channels[{name!r}]", values, shape, plus_inf=name in INFINITE_CHANNELS)
    return arrays


def _metadata_json(metadata: Any) -> str:
    """The ``skyref`` header text: ``json.dumps`` of the metadata."""
    problem = _metadata_problem(metadata)
    if problem:
        raise InputError("metadata", type(metadata).__name__, problem)
    try:
        return json.dumps(metadata)
    except (TypeError, ValueError) as error:
        raise InputError("metadata", type(metadata).__name__, f"must be JSON-serialisable ({error})") from None


def _metadata_from_header(header: Mapping[str, Any], path: Path) -> dict[str, Any]:
    """The metadata dict parsed from the ``skyref`` header attribute."""
    text = header.get(HEADER_ATTRIBUTE)
    if not isinstance(text, str):
        raise InputError("reference", str(path), f"has no {HEADER_ATTRIBUTE!r} string header attribute")
    try:
        metadata = json.loads(text)
    except json.JSONDecodeError as error:
        raise InputError("reference", str(path), f"malformed {HEADER_ATTRIBUTE!r} header ({error})") from None
    problem = _metadata_problem(metadata)
    if problem:
        raise InputError("reference", str(path), f"{HEADER_ATTRIBUTE!r} header: {problem}")
    return metadata


def _metadata_problem(metadata: Any) -> str | None:
    """Why ``metadata`` is not a dict holding the dicts ``case`` and ``render``, or None."""
    if not isinstance(metadata, dict):
        return "must be a dict"
    missing = [key for key in ("case", "render") if not isinstance(metadata.get(key), dict)]
    return f"must hold the dicts {' and '.join(map(repr, missing))}" if missing else None


def _read_only(array: np.ndarray) -> np.ndarray:
    """``array`` as float32, flagged read-only."""
    array = np.asarray(array, dtype=np.float32)
    array.flags.writeable = False
    return array
