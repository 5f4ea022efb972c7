"""Columns of air between a point and the sun, tabulated for the fast integrator's distance proposal.

The sun's transmittance at a point of radius r (m from the planet centre) whose sun direction
makes cos zenith μ_s with the local vertical is T_sun(λ) = exp(−Σ_c βex,c(λ)·N_c(r, μ_s)), with
N_c = ∫ρ_c dt (m) the column of constituent c's density profile along the sun ray to the top of
the atmosphere; the columns do not depend on λ, so one table serves rgb and spectral variants.
``SunColumns`` tabulates N_c (float64 quadrature, ``atmosphere.optical_depth.column``) on the
parametrisation of Bruneton's 2017 transmittance table (precomputed_atmospheric_scattering,
``functions.glsl``): x_r = ρ/H and x_μ = (d − d_min)/(d_max − d_min), with ρ = √(r² − R²),
H = √(R_t² − R²), d the distance to the top along the ray, d_min = R_t − r, d_max = ρ + H,
which puts half the table near the horizon, where the columns change fastest. The table is
read by bilinear interpolation in float32 (``mi.Texture2f``).

Where the sun ray from the point hits the ground (μ_s < −√(1 − R²/r²): the planet's shadow),
``visible`` is False and the table is not read.

The table is only ever used to shape a proposal, never as a transmittance in an estimate: its
interpolation error changes the variance of the fast integrator, not its mean (tested,
``tests/plugins/test_sun_columns.py``: |ΔT| ≲ 1e-2 away from the deep-shadow boundary).
"""

from __future__ import annotations

import json
from functools import cache

import drjit as dr
import mitsuba as mi
import numpy as np

from skyref.atmosphere.atmosphere import Atmosphere
from skyref.atmosphere.optical_depth import column

#: Table size: radii × directions.
RADII, COSINES = 32, 128
#: Relative tolerance of the columns' float64 quadrature: looser than ``column``'s default (a cheaper
#: table), still far below the bilinear interpolation error (|ΔT| ≲ 1e-2) of a table that shapes a proposal only.
COLUMN_RTOL = 1e-6
#: Floor (m) of d_max − d_min in x_μ = (d − d_min)/(d_max − d_min): keeps the division finite, 1 mm against
#: ranges of kilometres inside the atmosphere.
MIN_DISTANCE_RANGE = 1e-3


def table_coordinates(R: float, Rt: float, radii: int = RADII, cosines: int = COSINES):
    """Altitude, cosine and distance to the top of the table's texel centres (module docstring).

    Parameters
    ----------
    R : float
        Ground radius R (m).
    Rt : float
        Top radius R_t (m), > R.
    radii : int
        Texels along x_r.
    cosines : int
        Texels along x_μ.

    Returns
    -------
    tuple of numpy.ndarray
        (altitude (m), μ (cosine of the zenith angle, in [−1, 1]), distance to the top (m)), each of
        shape (radii, cosines).
    """
    x_r = (np.arange(radii) + 0.5) / radii
    x_mu = (np.arange(cosines) + 0.5) / cosines
    H = np.sqrt(Rt ** 2 - R ** 2)
    rho = (H * x_r)[:, None]
    r = np.sqrt(rho ** 2 + R ** 2)
    d_min, d_max = Rt - r, rho + H
    d = d_min + x_mu[None, :] * (d_max - d_min)
    mu = np.clip((H ** 2 - rho ** 2 - d ** 2) / (2 * r * d), -1.0, 1.0)
    return np.broadcast_to(r - R, d.shape), mu, d


@cache
def column_table(atmosphere_json: str) -> np.ndarray:
    """Columns N_c at the texel centres of an atmosphere's table (cached per atmosphere).

    Parameters
    ----------
    atmosphere_json : str
        ``Atmosphere.to_dict()`` as JSON with sorted keys (the cache key).

    Returns
    -------
    numpy.ndarray
        N_c (m), float64, shape (RADII, COSINES, constituents).
    """
    atmosphere = Atmosphere.from_dict(json.loads(atmosphere_json))
    h, mu, d = table_coordinates(atmosphere.ground_radius, atmosphere.top_radius)
    return np.stack([column(c.density, h, mu, d, atmosphere.ground_radius, rtol=COLUMN_RTOL)[0]
                     for c in atmosphere.constituents], axis=-1)


class SunColumns:
    """N_c(r, μ_s) by bilinear interpolation of ``column_table`` (float32)."""

    def __init__(self, atmosphere: Atmosphere):
        self.R, self.Rt = float(atmosphere.ground_radius), float(atmosphere.top_radius)
        self.H = float(np.sqrt(self.Rt ** 2 - self.R ** 2))
        table = column_table(json.dumps(atmosphere.to_dict(), sort_keys=True))
        self.count = table.shape[-1]
        self.texture = mi.Texture2f(mi.TensorXf(table.astype(np.float32)), use_accel=False)

    def visible(self, r2: mi.Float64, rmu: mi.Float64) -> mi.Bool:
        """Whether the sun ray from a point misses the ground sphere.

        Parameters
        ----------
        r2 : mi.Float64
            Squared radius r² of the point (m², from the planet centre).
        rmu : mi.Float64
            r·μ_s (m), μ_s the cosine of the sun's zenith angle at the point.

        Returns
        -------
        mi.Bool
            True where the sun ray misses the ground (the point is outside the planet's shadow).
        """
        return (rmu >= 0) | (r2 - rmu * rmu >= self.R ** 2)

    def columns(self, r2: mi.Float64, rmu: mi.Float64) -> list[mi.Float]:
        """Columns N_c toward the sun of each constituent, by bilinear interpolation of the table.

        The inputs are float64; the table's coordinates are computed in float32, which shapes a
        proposal only.

        Parameters
        ----------
        r2 : mi.Float64
            Squared radius r² of the points (m², from the planet centre).
        rmu : mi.Float64
            r·μ_s (m), μ_s the cosine of the sun's zenith angle at the points.

        Returns
        -------
        list of mi.Float
            N_c (m), one per constituent.
        """
        rho2 = mi.Float(dr.maximum(r2 - self.R ** 2, 0.0))
        r, mu_r = dr.sqrt(mi.Float(r2)), mi.Float(rmu)
        rho = dr.sqrt(rho2)
        d = dr.maximum(-mu_r + dr.sqrt(dr.maximum(mu_r * mu_r + (self.H * self.H - rho2), 0.0)), 0.0)
        d_min = self.Rt - r
        d_max = rho + self.H
        x_mu = (d - d_min) / dr.maximum(d_max - d_min, MIN_DISTANCE_RANGE)
        values = self.texture.eval(mi.Point2f(dr.clip(x_mu, 0.0, 1.0), dr.clip(rho / self.H, 0.0, 1.0)))
        return [values[c] for c in range(self.count)]
