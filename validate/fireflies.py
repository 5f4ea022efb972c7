"""Heavy tails of the fast integrator: per-sample radiance and the events that carry it.

A reference pixel is the mean of many path samples; it converges as its standard error says
only if no single sample carries a visible share of it. ``path_samples`` runs the fast
integrator's estimator (``plugins.fast.FastCore.radiance``) for one view direction on ``n``
independent paths, outside Mitsuba's film, and returns every path's radiance with the largest
factor of each kind it met (``plugins.fast.FACTORS``: the sun collision's weight, the
continuation's, the direction's value/pdf, Russian roulette's 1/survival, and the MIS-weighted
throughput). ``tail`` sums a run up: per channel the mean, the relative standard error of the
mean, and the largest single-sample share max_i L_i/Σ_i L_i (≈ 1/n for a light-tailed
estimator; a firefly is a share of 1e-2 or more), and the medians of the factors over all paths
beside those of the paths with the largest shares, which names the event that carries them.

``benchmarks/fireflies.py`` prints this for the hard skies; ``tests/validate/test_fireflies.py``
fails if a heavy tail returns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from skyref.atmosphere.atmosphere import Atmosphere
from skyref.scenes.case import sun_direction


@dataclass(frozen=True)
class PathSamples:
    """Per-path samples of the fast integrator.

    ``radiance`` (n, channels) per path, sr⁻¹ per unit sun irradiance; ``factors`` (n, kinds), the
    largest factor of each kind of ``plugins.fast.FACTORS`` the path met.
    """

    radiance: np.ndarray
    factors: np.ndarray


def path_samples(atmosphere: Atmosphere, sun_elevation_deg: float, view: tuple[float, float], n: int,
                 proposal: str = "sunlit", seed: int = 0, observer_altitude: float = 2.0,
                 max_depth: int = -1) -> PathSamples:
    """Independent paths of the fast integrator along one view, rgb mode, no scene shapes.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere (its ground albedo is used).
    sun_elevation_deg : float
        Sun elevation (deg); the sun is at azimuth 0.
    view : tuple of (float, float)
        The view's (elevation, azimuth) (deg).
    n : int
        Number of paths.
    proposal : str
        The fast integrator's distance proposal.
    seed : int
        Random seed.
    observer_altitude : float
        Observer altitude (m).
    max_depth : int
        Path depth (−1: unbounded).

    Returns
    -------
    PathSamples
        Each path's radiance and largest factors.
    """
    import drjit as dr
    import mitsuba as mi

    from skyref.plugins import use_mode
    from skyref.plugins.fast import FastCore
    from skyref.plugins.jit_atmosphere import JitAtmosphere

    use_mode("rgb")
    core = FastCore(JitAtmosphere(atmosphere, observer_altitude), max_depth, 5, float(atmosphere.ground_albedo),
                    False, proposal)
    core.diagnostics = True
    sampler = mi.load_dict({"type": "independent"})
    sampler.seed(seed, n)
    d = sun_direction(math.radians(view[0]), math.radians(view[1]))
    s = sun_direction(math.radians(sun_elevation_deg), 0.0)
    radiance, _, _, _ = core.radiance(mi.load_dict({"type": "scene"}), sampler, mi.Point3f(0.0, 0.0, 0.0),
                                   mi.Vector3f(*map(float, d)), mi.UnpolarizedSpectrum(0.0),
                                   mi.Vector3f(*map(float, s)), mi.UnpolarizedSpectrum(1.0),
                                   dr.full(mi.Bool, True, n))
    return PathSamples(np.array(radiance, dtype=np.float64).T,
                       np.array([np.array(f, dtype=np.float64) for f in core.factors]).T)


def largest_share(radiance: np.ndarray) -> np.ndarray:
    """Largest single-sample share max_i L_i / Σ_i L_i per channel (0 where the sum is 0).

    Parameters
    ----------
    radiance : numpy.ndarray
        (n, channels) per-path radiance.

    Returns
    -------
    numpy.ndarray
        (channels,), dimensionless in [0, 1].
    """
    total = radiance.sum(axis=0)
    return np.where(total > 0, radiance.max(axis=0) / np.where(total > 0, total, 1.0), 0.0)


def tail(samples: PathSamples, top: int = 8) -> dict:
    """Mean, relative standard error and largest share per channel.

    The factors' medians over all paths and over the ``top`` paths of largest share (their worst
    channel).

    Parameters
    ----------
    samples : PathSamples
        The paths.
    top : int
        How many paths of largest share the ``top_factors`` medians cover.

    Returns
    -------
    dict
        {"mean" (channels,) sr⁻¹ per unit sun irradiance, "relative_stderr", "largest_share" (channels,)
        dimensionless, "median_factors", "top_factors" (factor name → median)}.
    """
    from skyref.plugins.fast import FACTORS

    L = samples.radiance
    mean = L.mean(axis=0)
    rel = np.where(mean > 0, L.std(axis=0, ddof=1) / np.sqrt(len(L)) / np.where(mean > 0, mean, 1.0), 0.0)
    shares = L / np.where(L.sum(axis=0) > 0, L.sum(axis=0), 1.0)
    worst = np.argsort(-shares.max(axis=1))[:top]
    return {"mean": mean, "relative_stderr": rel, "largest_share": largest_share(L),
            "median_factors": dict(zip(FACTORS, np.median(samples.factors, axis=0))),
            "top_factors": dict(zip(FACTORS, np.median(samples.factors[worst], axis=0)))}
