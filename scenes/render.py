"""Render a Case in passes: the mean image, its per-pixel standard error, the record.

Samples are split into passes of at most ``pass_spp`` samples per pixel, each a
separate ``mi.render`` with its own seed (``pass_seed(seed, pass)``): memory stays bounded
at any resolution, and the spread of the pass means gives the standard error of
the mean (std(passes, ddof=1)/√passes for equal passes). The same seed gives bitwise
identical output (passes run on one Dr.Jit thread: ``single_thread``).

Spectral mode: the film accumulates Mitsuba's relative XYZ (a flat unit spectrum
has Y = 1); multiplied by ∫ȳ dλ it is absolute CIE XYZ, which is reduced to linear
Rec.709 by ``skyref.atmosphere.spectrum`` (the README's "Physics API": radiometry).
"""

import math
import numbers
import os
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import cache
from typing import Any

import numpy as np

from skyref.atmosphere.spectrum import (SPECTRAL_WAVELENGTHS, cie_xyz, cie_y_normalisation, solar_irradiance,
                                        xyz_to_rec709)
from skyref.errors import InputError, finite_text, positive
from skyref.scenes.case import Case
from skyref.scenes.projection import check_camera, pixel_directions

#: Samples per pixel of a pass unless another size is asked for: a pass's memory grows with
#: pixels × pass spp (``BYTES_PER_LANE``), and smaller passes give more of them for the standard error.
DEFAULT_PASS_SPP = 64
#: The integrator references are rendered with unless another is asked for (``scenes.sky.INTEGRATORS``).
DEFAULT_INTEGRATOR = "fast"
#: The ``stokes`` entry of a polarised reference's header: which channels hold Q, U, V and their frame
#: (``skyref.atmosphere.stokes``, docs/CONTRACT.md).
STOKES_HEADER = {"channels": {"S1": "Q", "S2": "U", "S3": "V"},
                 "frame": "per pixel, the meridian: light travelling toward the camera along d = -v (v the view "
                          "direction, observer frame, +Z zenith) is referred to e1 = the zenith projected "
                          "perpendicular to d, normalised ('up' in the image; straight up or down, the perpendicular "
                          "basis of skyref.atmosphere.stokes), e2 = d x e1; Q = I(e1) - I(e2), U = I((e1+e2)/sqrt2) - "
                          "I((e1-e2)/sqrt2), V with Mitsuba's sign"}
#: The fewest passes of a render: the standard error is estimated from the spread of the pass
#: means, which needs at least 2; 4 gives it 3 degrees of freedom.
MIN_PASSES = 4
#: Base seeds are integers 0 ≤ seed < SEED_LIMIT and a render has at most PASS_LIMIT passes: then the
#: pass seeds seed·2¹⁶ + pass (``pass_seed``, on which existing references and caches depend bitwise)
#: of two different (seed, pass) never collide.
SEED_LIMIT = 2 ** 16
PASS_LIMIT = 2 ** 16
#: Pixel channels with radiance at most this fraction of the median positive radiance are
#: left out of the error estimate (their relative error is meaningless, e.g. a black ground).
NEGLIGIBLE = 1e-3
#: The percentile of the per-pixel-channel relative standard error that must reach the target.
ERROR_PERCENTILE = 95.0


@dataclass(frozen=True)
class Rendered:
    """A rendered Case: the mean image, its standard error, the record and the AOVs.

    Attributes
    ----------
    radiance : numpy.ndarray
        Mean radiance in the mode's units (``scenes.case.UNITS``), shape (H, W, 3).
    stderr : numpy.ndarray
        Its standard error, same units and shape.
    xyz : numpy.ndarray or None
        Absolute CIE XYZ in spectral mode, shape (H, W, 3); None in rgb mode.
    record : dict of str to Any
        The render record (``render_record``).
    aovs : dict of str to (numpy.ndarray, numpy.ndarray)
        The integrator's AOVs (``aov_layers``) as name → (mean, stderr), shape (H, W, 3), or
        (H, W, 1) for ``depth`` (m).
    """

    radiance: np.ndarray
    stderr: np.ndarray
    xyz: np.ndarray | None
    record: dict[str, Any]
    aovs: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)


#: A pass traces width × height × pass spp paths at once (one Dr.Jit wavefront of "lanes"), so what
#: it holds grows with that product. The loops are symbolic: a lane keeps only its sampler state
#: and film sample, at most 20 bytes a lane on the llvm variant (benchmarks/README.md).
#: ``BYTES_PER_LANE`` allows 32, 1.6 times that upper bound, and ``PASS_MEMORY`` is 16 GiB, two
#: thirds of the 24 GiB of the 2-core machine the suite is timed on: 2²⁹ lanes, e.g. 4096×2048 at
#: 64 spp. The environment variable
#: ``SKYREF_PASS_MEMORY_GIB`` sets another limit (a larger machine, or a GPU's memory).
BYTES_PER_LANE = 32
PASS_MEMORY = 16 * 2 ** 30
#: Dr.Jit indexes a wavefront with 32-bit integers: a larger one fails inside it ("invalid size").
MAX_LANES = 2 ** 32 - 1


def pass_memory_limit() -> int:
    """The bytes a pass may take: ``SKYREF_PASS_MEMORY_GIB`` GiB if set, else ``PASS_MEMORY``.

    Returns
    -------
    int
        The limit (bytes).

    Raises
    ------
    InputError
        If ``SKYREF_PASS_MEMORY_GIB`` is not a positive number.
    """
    text = os.environ.get("SKYREF_PASS_MEMORY_GIB")
    if text is None:
        return PASS_MEMORY
    return int(positive("SKYREF_PASS_MEMORY_GIB", finite_text("SKYREF_PASS_MEMORY_GIB", text)) * 2 ** 30)


def check_pass_size(camera: dict[str, Any], pass_spp: int) -> int:
    """The lanes (pixels × pass spp) of one pass of a camera, checked before any work.

    Parameters
    ----------
    camera : dict of str to Any
        Camera metadata (``scenes.projection.check_camera``).
    pass_spp : int
        Samples per pixel of the pass.

    Returns
    -------
    int
        The lanes (paths traced at once).

    Raises
    ------
    InputError
        If the camera is invalid, or the wavefront is more than Dr.Jit can index (``MAX_LANES``)
        or its estimated memory (``BYTES_PER_LANE`` a lane) is more than ``pass_memory_limit()``.
    """
    checked = check_camera(camera)
    width, height = checked["width"], checked["height"]
    lanes = width * height * pass_spp
    memory, limit = lanes * BYTES_PER_LANE, pass_memory_limit()
    size = f"{width}x{height}"
    remedy = "lower the width and height (--width/--height) or the samples per pass (--pass-spp)"
    if lanes > MAX_LANES:
        raise InputError("image size", size, f"a pass of {pass_spp} spp is {lanes:.3g} paths at once, more than "
                                             f"the {MAX_LANES + 1:.3g} Dr.Jit can index: {remedy}")
    if memory > limit:
        raise InputError("image size", size, f"a pass of {pass_spp} spp is {lanes:.3g} paths at once, about "
                                             f"{memory / 2 ** 30:.3g} GiB at {BYTES_PER_LANE} bytes each, over "
                                             f"the {limit / 2 ** 30:.3g} GiB limit (SKYREF_PASS_MEMORY_GIB): {remedy}")
    return lanes


def sampler_count(n: int) -> int:
    """The sample count Mitsuba 3.9's ``multijitter`` uses when asked for n: a k × ⌈n/k⌉ grid, k = ⌊√n⌋.

    Tested against the sampler in ``tests/scenes/test_render.py``.

    Parameters
    ----------
    n : int
        The samples per pixel asked for, ≥ 1.

    Returns
    -------
    int
        k·⌈n/k⌉ samples per pixel.
    """
    k = math.isqrt(n)
    return k * math.ceil(n / k)


def pass_size(pass_spp: int) -> int:
    """The largest count ≤ ``pass_spp`` (≥ 1) that the sampler takes as it is.

    Parameters
    ----------
    pass_spp : int
        Samples per pixel asked for.

    Returns
    -------
    int
        Samples per pixel, ≥ 1, with ``sampler_count`` of it equal to itself.
    """
    size = max(pass_spp, 1)
    while sampler_count(size) != size:
        size -= 1
    return size


def pass_plan(spp: int, pass_spp: int = DEFAULT_PASS_SPP) -> list[int]:
    """Samples per pixel of each pass of a render.

    At least ``MIN_PASSES`` equal passes (for a standard error) of the largest size ≤ ``pass_spp``
    that the sampler takes (``pass_size``); their sum is ``spp`` rounded up to a whole number of
    passes.

    Parameters
    ----------
    spp : int
        Samples per pixel of the render, ≥ ``MIN_PASSES``.
    pass_spp : int, optional
        Most samples per pixel of a pass (default ``DEFAULT_PASS_SPP``).

    Returns
    -------
    list of int
        Samples per pixel of each pass.

    Raises
    ------
    InputError
        If ``spp`` is not an integer ≥ ``MIN_PASSES`` or needs more than ``PASS_LIMIT`` passes.
    """
    if not isinstance(spp, int) or spp < MIN_PASSES:
        raise InputError("spp", spp, f"must be an integer >= {MIN_PASSES} (one sample per pass at least)")
    size = pass_size(min(pass_spp, spp // MIN_PASSES))
    count = math.ceil(spp / size)
    if count > PASS_LIMIT:
        raise InputError("spp", spp, f"needs {count} passes of {size} spp, more than the {PASS_LIMIT} a render "
                                     "may have (raise pass_spp)")
    return [size] * count


def check_seed(seed: Any, field: str = "seed") -> int:
    """A base seed, checked: an integer 0 ≤ seed < 2¹⁶ (``SEED_LIMIT``).

    Parameters
    ----------
    seed : Any
        The base seed.
    field : str, optional
        The name the error message gives it (default "seed").

    Returns
    -------
    int
        The seed.

    Raises
    ------
    InputError
        Unless the seed is an integer (not a bool) in [0, SEED_LIMIT).
    """
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or not 0 <= seed < SEED_LIMIT:
        raise InputError(field, seed, f"must be an integer in [0, {SEED_LIMIT - 1}] "
                                      f"(pass seeds are seed * {PASS_LIMIT} + pass)")
    return int(seed)


def pass_seed(seed: int, index: int) -> int:
    """The Mitsuba seed of a pass of a render: seed·2¹⁶ + index.

    Distinct for every (seed, pass), since every route to a pass comes here and a seed outside
    [0, 2¹⁶) (``check_seed``) or a pass index outside [0, 2¹⁶) (``PASS_LIMIT``) is refused.

    Parameters
    ----------
    seed : int
        The render's base seed.
    index : int
        The pass's index.

    Returns
    -------
    int
        The Mitsuba seed.

    Raises
    ------
    InputError
        If the seed or the index is out of range.
    """
    check_seed(seed)
    if not 0 <= index < PASS_LIMIT:
        raise InputError("passes", index + 1, f"a render may have at most {PASS_LIMIT} passes "
                                              "(ask for fewer samples or raise pass_spp)")
    return seed * 0x10000 + index


def relative_error_p95(radiance: np.ndarray, stderr: np.ndarray) -> float:
    """The render's error estimate: a percentile of the relative standard error.

    The ``ERROR_PERCENTILE``th percentile of stderr/radiance over the pixel channels whose
    radiance exceeds ``NEGLIGIBLE`` × the median positive radiance.

    Parameters
    ----------
    radiance : numpy.ndarray
        Mean radiance, any units, shape (H, W, 3).
    stderr : numpy.ndarray
        Its standard error, same units and shape.

    Returns
    -------
    float
        The estimate, dimensionless; 0 for a black image.
    """
    positive = radiance[radiance > 0]
    if positive.size == 0:
        return 0.0
    mask = radiance > NEGLIGIBLE * np.median(positive)
    return float(np.percentile(stderr[mask] / radiance[mask], ERROR_PERCENTILE))


def render_record(integrator: str, max_depth: int, seed: int, aovs: bool, passes: list[int], seconds: float,
                  wall_seconds: float, relative_error_p95: float, target_error: float | None = None) -> dict[str, Any]:
    """The record of a render (the ``render`` of a reference's header), whichever route made it.

    The routes are ``render_case``, ``scenes.job.render_job`` and ``combined``.

    Parameters
    ----------
    integrator : str
        The integrator's name (``scenes.sky.INTEGRATORS``).
    max_depth : int
        Its longest path (−1: unbounded).
    seed : int
        The base seed.
    aovs : bool
        Whether the integrator wrote its AOVs.
    passes : list of int
        Samples per pixel of each pass.
    seconds : float
        Time spent rendering (s).
    wall_seconds : float
        Wall time of the whole render (s).
    relative_error_p95 : float
        The estimate's error (``relative_error_p95``), dimensionless.
    target_error : float or None, optional
        The error it was rendered to; None (default): a fixed spp.

    Returns
    -------
    dict of str to Any
        The settings, ``passes`` and their sum ``spp``, the times, the errors, the versions of the
        software and the ground's description.
    """
    import drjit as dr
    import mitsuba as mi

    from skyref import __version__

    return {"integrator": integrator, "spp": sum(passes), "passes": list(passes), "seed": seed,
            "max_depth": max_depth, "aovs": aovs, "seconds": seconds, "wall_seconds": wall_seconds,
            "relative_error_p95": relative_error_p95, "target_error": target_error,
            "versions": {"skyref": __version__, "mitsuba": mi.__version__, "drjit": dr.__version__},
            "ground": "float64-built triangle mesh in the observer frame (scenes.ground)"}


def merge_passes(spp: list[int], radiance: list[np.ndarray], xyz: list[np.ndarray] | None = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Merge passes: the sample-weighted mean and the standard error of the mean.

    The standard error is √(Σ w_i (x_i − x̄)²/(P − 1)), w_i = n_i/N (``mean_and_stderr``).

    Parameters
    ----------
    spp : list of int
        Samples per pixel n_i of each pass, P ≥ 2 passes.
    radiance : list of numpy.ndarray
        Each pass's radiance, shape (H, W, 3).
    xyz : list of numpy.ndarray, optional
        Each pass's XYZ (spectral mode), shape (H, W, 3).

    Returns
    -------
    tuple
        (mean, stderr, XYZ mean or None), each shape (H, W, 3), in the passes' units.

    Raises
    ------
    InputError
        If there are fewer than 2 passes.
    """
    if len(spp) < 2:
        raise InputError("passes", len(spp), "a standard error needs at least 2 passes")
    mean, stderr = mean_and_stderr(spp, radiance)
    xyz_mean = None if xyz is None else mean_and_stderr(spp, xyz)[0]
    return mean, stderr, xyz_mean


def mean_and_stderr(spp: list[int], images: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """The sample-weighted mean of pass images and its standard error.

    Pass means x_i of n_i samples have variance σ²/n_i, so E[Σ n_i (x_i − x̄)²] = (P − 1)σ² and
    the mean's variance σ²/N is estimated by Σ w_i (x_i − x̄)²/(P − 1), w_i = n_i/N. Infinite
    values (``depth`` of the sky) stay infinite, with an infinite standard error.

    Parameters
    ----------
    spp : list of int
        Samples per pixel n_i of each pass, P ≥ 2 passes.
    images : list of numpy.ndarray
        Each pass's image, shape (H, W, C).

    Returns
    -------
    tuple of numpy.ndarray
        (mean, standard error), in the images' units, each shape (H, W, C).
    """
    weights = np.array(spp, dtype=np.float64)[:, None, None, None] / sum(spp)
    stacked = np.stack(images)
    mean = np.sum(weights * stacked, axis=0)
    with np.errstate(invalid="ignore"):
        variance = np.sum(weights * (stacked - mean) ** 2, axis=0) / (len(spp) - 1)
    return mean, np.sqrt(np.where(np.isfinite(mean), variance, np.inf))


def merge_aovs(spp: list[int], aovs: list[dict[str, np.ndarray]]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Merge the passes' AOVs (``mean_and_stderr``).

    Parameters
    ----------
    spp : list of int
        Samples per pixel of each pass.
    aovs : list of dict of str to numpy.ndarray
        Each pass's AOVs by name (``aov_layers``).

    Returns
    -------
    dict of str to (numpy.ndarray, numpy.ndarray)
        Name → (mean, stderr); empty without AOVs.
    """
    return {name: mean_and_stderr(spp, [a[name] for a in aovs]) for name in (aovs[0] if aovs else {})}


@contextmanager
def single_thread(active: bool = True) -> Iterator[None]:
    """Dr.Jit on one thread while active, so renders are bitwise reproducible.

    On one thread the film sums each pixel's samples in a fixed order. On several threads its
    float32 atomic additions come in a varying order, and the same pass differs from run to run in
    the last bits (~1 ulp).

    Parameters
    ----------
    active : bool, optional
        False leaves the thread count as it is (default True).

    Yields
    ------
    None
        Inside the block, Dr.Jit runs on one thread; the count is restored on leaving.
    """
    import drjit as dr

    threads = dr.thread_count()
    if not active or threads == 1:
        yield
        return
    dr.set_thread_count(1)
    try:
        yield
    finally:
        dr.set_thread_count(threads)


def aov_layers(image: np.ndarray, mode: str, names: Sequence[str]) -> dict[str, np.ndarray]:
    """The integrator's AOVs from the channels after R, G, B of a pass, in the mode's units.

    The channels are grouped by the name before their dot (``order1.R`` … → ``order1``; the fast
    integrator's ``plugins.fast.aov_names``). In spectral mode the radiance-like AOVs (all but
    ``depth``, the Stokes components ``S1``–``S3`` included) are reduced from Mitsuba's relative
    XYZ to Rec.709 as the radiance is, and ``transmittance`` is the Rec.709 of the sun's spectrum
    attenuated along the camera segment over that of the sun (the transmittance of the
    top-of-atmosphere sunlight's colour).

    Parameters
    ----------
    image : numpy.ndarray
        A pass's film, shape (H, W, C): R, G, B, then the channels ``names``.
    mode : str
        "rgb" or "spectral".
    names : sequence of str
        The film's channel names after R, G, B (``NAME.R``/``NAME.G``/``NAME.B`` or ``NAME.X`` …;
        ``depth.Z``).

    Returns
    -------
    dict of str to numpy.ndarray
        Name → layer, shape (H, W, 3), ``depth`` (m) shape (H, W, 1); empty for a film of only
        R, G, B.
    """
    groups: dict[str, list[int]] = {}
    for k, name in enumerate(names):
        groups.setdefault(name.split(".")[0], []).append(3 + k)
    layers = {name: image[..., channels] for name, channels in groups.items()}
    if mode == "spectral":
        layers = {name: layer if name == "depth" else xyz_to_rec709(layer * cie_y_normalisation())
                  for name, layer in layers.items()}
        if "transmittance" in layers:
            layers["transmittance"] = layers["transmittance"] / sun_rec709()
    return layers


@cache
def sun_rec709() -> np.ndarray:
    """Linear Rec.709 of the ASTM G173 top-of-atmosphere sun (W m⁻², CIE-weighted), shape (3,)."""
    return xyz_to_rec709(cie_xyz(solar_irradiance(SPECTRAL_WAVELENGTHS), SPECTRAL_WAVELENGTHS))


def off_sky_cleared(aovs: dict[str, np.ndarray], sky: np.ndarray) -> dict[str, np.ndarray]:
    """AOVs cleared off the camera's sky mask, as R, G, B are there: 0, and ``depth`` +inf (no surface).

    The sensors give the pixels off the mask rays of weight zero (``plugins.sensors``), and Mitsuba
    weighs only the radiance by a ray's weight, not an integrator's AOVs.

    Parameters
    ----------
    aovs : dict of str to numpy.ndarray
        Name → layer, shape (H, W, C) (``aov_layers``).
    sky : numpy.ndarray
        (H, W) bool, the rendered pixels (``scenes.projection.pixel_directions``' mask).

    Returns
    -------
    dict of str to numpy.ndarray
        The same layers, cleared off ``sky``.
    """
    return {name: np.where(sky[..., None], layer, np.inf if name == "depth" else 0.0) for name, layer in aovs.items()}


def pass_image(scene, spp: int, seed: int, case: Case) -> tuple[np.ndarray, np.ndarray | None, dict]:
    """Render one pass of a loaded scene.

    Parameters
    ----------
    scene : mitsuba.Scene
        The scene of ``case`` (``scenes.sky.sky_scene``).
    spp : int
        Samples per pixel.
    seed : int
        The Mitsuba seed (``pass_seed``).
    case : Case
        The Case: its mode ("rgb" or "spectral") and camera.

    Returns
    -------
    tuple
        (radiance in the mode's units, shape (H, W, 3); absolute XYZ (H, W, 3) or None in rgb
        mode; AOVs by name, ``aov_layers``, cleared off the camera's sky mask, ``off_sky_cleared``).
    """
    import mitsuba as mi

    mode = case.mode
    image = np.array(mi.render(scene, spp=spp, seed=seed), dtype=np.float64)
    aovs = off_sky_cleared(aov_layers(image, mode, scene.integrator().aov_names()), pixel_directions(case.camera)[1])
    if mode == "rgb":
        return image[..., :3], None, aovs
    xyz = image[..., :3] * cie_y_normalisation()
    return xyz_to_rec709(xyz), xyz, aovs


def render_case(case: Case, spp: int, integrator: str = DEFAULT_INTEGRATOR, max_depth: int = -1, seed: int = 0,
                pass_spp: int = DEFAULT_PASS_SPP, progress: Callable[[int, int], None] | None = None,
                first_pass: int = 0, device: str = "llvm", aovs: bool = False, deterministic: bool = True) -> Rendered:
    """Render a sky Case in passes in this process.

    The record's ``seconds`` and ``wall_seconds`` are both the wall time of the scene build and
    the passes.

    Parameters
    ----------
    case : Case
        The Case.
    spp : int
        Samples per pixel (``pass_plan``).
    integrator : str, optional
        One of ``scenes.sky.INTEGRATORS`` (default ``DEFAULT_INTEGRATOR``).
    max_depth : int, optional
        Longest path, −1 (default): unbounded.
    seed : int, optional
        The base seed (``check_seed``), default 0.
    pass_spp : int, optional
        Most samples per pixel of a pass (default ``DEFAULT_PASS_SPP``).
    progress : callable, optional
        Called as ``progress(done, total)`` after each pass.
    first_pass : int, optional
        Numbers the passes of a render that extends another one with the same seed that had that
        many passes (default 0).
    device : str, optional
        "llvm" (default), or "cuda" to render on a GPU (``plugins.use_mode``).
    aovs : bool, optional
        Ask the fast integrator for its AOVs (``Rendered.aovs``).
    deterministic : bool, optional
        True (default) renders on one Dr.Jit thread; False on every thread (``single_thread``).

    Returns
    -------
    Rendered
        The mean image, its standard error, the record and the AOVs.

    Raises
    ------
    InputError
        If a setting is invalid (spp, seed, pass size, integrator, camera).
    """
    from skyref.plugins import use_mode
    from skyref.scenes.sky import integrator_dict, polarized_variant, sky_scene

    plan = pass_plan(spp, pass_spp)
    pass_seed(seed, first_pass + len(plan) - 1)  # the seed and the last pass checked before any work
    check_pass_size(case.camera, max(plan))
    use_mode(case.mode, device, polarized_variant(case, integrator))
    start = time.perf_counter()
    scene = sky_scene(case, integrator_dict(integrator, max_depth, aovs))
    passes = []
    with single_thread(deterministic):
        for i, n in enumerate(plan):
            passes.append(pass_image(scene, n, pass_seed(seed, first_pass + i), case))
            if progress:
                progress(i + 1, len(plan))
    mean, stderr, xyz = merge_passes(plan, [p[0] for p in passes],
                                     None if case.mode == "rgb" else [p[1] for p in passes])
    layers = merge_aovs(plan, [p[2] for p in passes])
    seconds = time.perf_counter() - start
    record = render_record(integrator, max_depth, seed, aovs, plan, seconds, seconds, relative_error_p95(mean, stderr))
    return Rendered(mean, stderr, xyz, record, layers)


def compile_kernels(case: Case, integrator: str = DEFAULT_INTEGRATOR, max_depth: int = -1,
                    pass_spp: int = DEFAULT_PASS_SPP, aovs: bool = False) -> None:
    """Render one throw-away pass so that Dr.Jit compiles the kernels of passes of a size before anything is timed.

    Dr.Jit compiles the kernels or loads them from its cache. They depend on the pass size (the
    sampler's grid) and on ``aovs``, so a smaller warm-up pass would compile other ones.

    Parameters
    ----------
    case : Case
        The Case.
    integrator : str, optional
        One of ``scenes.sky.INTEGRATORS`` (default ``DEFAULT_INTEGRATOR``).
    max_depth : int, optional
        Longest path, −1 (default): unbounded.
    pass_spp : int, optional
        Samples per pixel of the passes to come (default ``DEFAULT_PASS_SPP``).
    aovs : bool, optional
        Whether those passes ask for the AOVs.
    """
    import mitsuba as mi

    from skyref.plugins import use_mode
    from skyref.scenes.sky import integrator_dict, polarized_variant, sky_scene

    use_mode(case.mode, polarized=polarized_variant(case, integrator))
    with single_thread():
        mi.render(sky_scene(case, integrator_dict(integrator, max_depth, aovs)), spp=pass_size(pass_spp), seed=2 ** 31)


def write_rendered(path, case: Case, rendered: Rendered) -> None:
    """Write a rendered Case as a reference EXR (docs/CONTRACT.md).

    Channels R, G, B, stderr.*, X, Y, Z in spectral mode, each AOV as ``NAME.R/G/B`` (``depth.Z``)
    with ``stderr.NAME.*``, and the ``skyref`` header with the Case and the render record (and, for a
    polarised Case, ``STOKES_HEADER`` as ``stokes``).

    Parameters
    ----------
    path : str or os.PathLike
        The EXR to write.
    case : Case
        The Case rendered.
    rendered : Rendered
        The render.
    """
    from skyref.scenes.reference import write_reference

    extra = {} if rendered.xyz is None else dict(zip("XYZ", rendered.xyz.transpose(2, 0, 1)))
    for name, (mean, stderr) in rendered.aovs.items():
        components = "Z" if mean.shape[-1] == 1 else "RGB"
        for k, c in enumerate(components):
            extra[f"{name}.{c}"] = mean[..., k]
            extra[f"stderr.{name}.{c}"] = stderr[..., k]
    header = {"case": case.to_dict(), "render": rendered.record} | ({"stokes": STOKES_HEADER} if case.polarized else {})
    write_reference(path, rendered.radiance, rendered.stderr, header, extra)


def combined(first: Rendered, second: Rendered) -> Rendered:
    """Two independent renders of the same Case as one.

    The sample-weighted mean, with stderr² = (N₁/N)²σ₁² + (N₂/N)²σ₂²; in the record
    (``render_record``'s keys) passes, seconds and wall seconds added up, the relative error that
    of the combined estimate, no target error; the AOVs both have, combined alike.

    Parameters
    ----------
    first, second : Rendered
        The renders, of N₁ and N₂ samples per pixel.

    Returns
    -------
    Rendered
        The combined render.
    """
    n1, n2 = first.record["spp"], second.record["spp"]
    w1, w2 = n1 / (n1 + n2), n2 / (n1 + n2)
    radiance = w1 * first.radiance + w2 * second.radiance
    stderr = np.sqrt((w1 * first.stderr) ** 2 + (w2 * second.stderr) ** 2)
    xyz = None if first.xyz is None else w1 * first.xyz + w2 * second.xyz
    record = dict(first.record, spp=n1 + n2, passes=first.record["passes"] + second.record["passes"],
                  seconds=first.record["seconds"] + second.record["seconds"],
                  wall_seconds=_wall_seconds(first.record) + _wall_seconds(second.record),
                  relative_error_p95=relative_error_p95(radiance, stderr), target_error=None)
    aovs = {name: (w1 * mean + w2 * second.aovs[name][0],
                   np.sqrt((w1 * error) ** 2 + (w2 * second.aovs[name][1]) ** 2))
            for name, (mean, error) in first.aovs.items() if name in second.aovs}
    return Rendered(radiance, stderr, xyz, record, aovs)


def _wall_seconds(record: dict[str, Any]) -> float:
    """A record's wall seconds, or its ``seconds`` (``render_case``'s wall time) where it has none.

    References cached without ``wall_seconds`` in their record stay readable.
    """
    return record.get("wall_seconds", record["seconds"])
