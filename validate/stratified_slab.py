"""A skyref atmosphere as a plane-parallel slab of homogeneous layers.

For the successive-orders solver (``validate.plane_parallel``).

On a flat planet (the plane-parallel limit) the air between the ground and the top of the
atmosphere (``Atmosphere.thickness``) is a slab in which constituent c has the density ρ_c(z) of
its profile. Cut at altitudes 0 = z_0 < z_1 < … < z_N = top, layer k holds the vertical column

    N_c,k = ∫_{z_k}^{z_{k+1}} ρ_c(z) dz  (m; ``atmosphere.optical_depth.column`` along the vertical,
                                        float64 quadrature to 1e-8, exact for any planet radius),

so that its optical depth τ_k = Σ_c N_c,k βex,c(λ), its single-scattering albedo
ω_k = Σ_c N_c,k βsc,c(λ) / τ_k and its phase function Σ_c w_c,k Φ_c, w_c,k the constituent's share
of the layer's scattering (``Layer.mixture``; coefficients add over constituents, Hoffman & Preetham
2002, Eqs. 4, 8, 9).
Each layer carries the exact amount of every constituent; only how they are spread inside it is
averaged. That layering error falls as O(N⁻²) (a layer's properties vary linearly across it to
first order, and the first-order error of replacing them by their mean cancels) and is measured
by doubling N (``tests/validate/test_stratified_slab.py``).

Cuts (``layer_altitudes``): ``layers`` layers of equal vertical optical depth at the wavelength, so
that they are thinnest where the air is densest (at the ground, where a 1.2 km aerosol changes the
mixture fastest), plus every density breakpoint (the ozone tent's corners) so that no layer
straddles a kink of a profile.
"""

import numpy as np

from skyref.atmosphere.atmosphere import Atmosphere
from skyref.atmosphere.optical_depth import column, optical_depth
from skyref.errors import InputError
from skyref.validate.plane_parallel import Layer, Slab

#: Altitudes of the table of optical depth inverted for the cuts (evenly spaced, ground to top).
DEPTH_TABLE = 1025


def depth_above(atmosphere: Atmosphere, wavelength: float, altitude: np.ndarray) -> np.ndarray:
    """Vertical optical depth of the air between each altitude and the top.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    wavelength : float
        Wavelength (nm).
    altitude : numpy.ndarray
        Altitudes above the ground (m), in [0, top].

    Returns
    -------
    numpy.ndarray
        τ, dimensionless, the shape of ``altitude``.
    """
    altitude = np.asarray(altitude, dtype=float)
    return optical_depth(atmosphere, [wavelength], altitude, 1.0, atmosphere.thickness - altitude)[..., 0]


def layer_altitudes(atmosphere: Atmosphere, wavelength: float, layers: int) -> np.ndarray:
    """The cuts z_0 = 0 < … < z_N = top (m).

    ``layers`` layers of equal vertical optical depth at ``wavelength`` (from a table of
    ``DEPTH_TABLE`` altitudes, interpolated), plus every density breakpoint inside the atmosphere.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    wavelength : float
        Wavelength (nm).
    layers : int
        Layers of equal optical depth, ≥ 1.

    Returns
    -------
    numpy.ndarray
        The cuts (m), increasing, shape (N + 1,).

    Raises
    ------
    InputError
        If ``layers`` < 1.
    """
    if layers < 1:
        raise InputError("layers", layers, "must be >= 1")
    top = atmosphere.thickness
    table = np.linspace(0.0, top, DEPTH_TABLE)
    depth = depth_above(atmosphere, wavelength, table)
    targets = depth[0] * (1 - np.arange(1, layers) / layers)
    cuts = np.interp(targets, depth[::-1], table[::-1])
    kinks = [b for c in atmosphere.constituents for b in c.density.breakpoints if 0 < b < top]
    return np.unique(np.concatenate([[0.0, top], cuts, kinks]))


def stratified_slab(atmosphere: Atmosphere, wavelength: float, layers: int) -> Slab:
    """The atmosphere at one wavelength as a ``Slab`` over its Lambertian ground (module docstring).

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    wavelength : float
        Wavelength (nm).
    layers : int
        Layers of equal optical depth (``layer_altitudes``), ≥ 1.

    Returns
    -------
    Slab
        The layers between the cuts of ``layer_altitudes``, top first.

    Raises
    ------
    InputError
        If ``layers`` < 1.
    """
    edges = layer_altitudes(atmosphere, wavelength, layers)
    lows, thickness = edges[:-1], np.diff(edges)
    band = np.array([float(wavelength)])
    parts = []
    for constituent in atmosphere.constituents:
        amount, _ = column(constituent.density, lows, 1.0, thickness, atmosphere.ground_radius)
        parts.append((amount * constituent.extinction(band)[0], amount * constituent.scattering(band)[0],
                      constituent.phase))
    cut = [Layer.mixture([(extinction[k], scattering[k], phase) for extinction, scattering, phase in parts])
           for k in range(len(lows))]
    return Slab(tuple(reversed(cut)), atmosphere.ground_albedo)
