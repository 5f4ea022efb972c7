"""The per-wavelength loops of Hillaire 2020's ray march and LUT lookups, compiled with numba.

``scattered_luminance`` is the inner part of IntegrateScatteredLuminance in Hillaire's reference
repository (sebh/UnrealEngineSkyAtmosphere, RenderSkyRayMarching.hlsl) for a block of k rays of n
steps whose per-sample geometry ``hillaire._march_block`` has prepared: the single-scattering
integral (Hoffman & Preetham 2002, Eq. 14–16) plus the multiple scattering σ_s Ψ_ms (Hillaire 2020, Eq. 9–10),
the source integrated over each step with constant σ_t (Frostbite's energy-conserving form). Per ray,
step and wavelength λ:

    w = (1 − e^{−σ_t dt})/σ_t  (dt where σ_t dt = 0)   the step's integral of e^{−σ_t x} dx (m)
    S = σ_s,Φ T_sun + σ_s Ψ_ms                          the source (m⁻¹ sr⁻¹ per unit solar irradiance)
    L += T w S,  L_f += T w σ_s,  then  T ← T e^{−σ_t dt}

with T the transmittance from the ray's start to the step, σ_t = Σ_p ρ_p βex,p, σ_s = Σ_p ρ_p βsc,p
and σ_s,Φ = Σ_p ρ_p B_p(ν) over the density profiles p (B the phase-weighted scattering at the ray's
ν; σ_s/4π without a phase), T_sun and Ψ_ms bilinear lookups of the transmittance and
multiple-scattering LUTs, T_sun times the sun's visibility (0 in the planet's shadow).
e^{−σ_t dt} − 1 comes precomputed by the caller: numpy's vectorised float32 expm1 is faster than
a compiled scalar one. ``bilinear_lookups`` and ``trilinear_lookups`` are the per-pixel lookups of
``hillaire._filtered``: nested lerps a + f(b − a), along the columns, then the rows, then the slices.

Everything is float32, in the order of the numpy formulation of the march, so the results equal it
to float32 rounding (``tests/atmosphere/models/test_hillaire_march.py`` checks it). Why compiled: in
numpy the march is ~45 passes over (rays, steps, nλ) arrays, here one per ray (the measured
agreement and speed-up: ``benchmarks/README.md``, "Model tables: build times and accuracy"). Each
loop over λ touches few arrays, which are contiguous, and ``error_model="numpy"`` lets a division by
zero give inf instead of raising: so LLVM vectorises them.
The functions release the GIL (``nogil``), so ``hillaire._march`` runs blocks of rays in threads;
they are compiled on first use and cached on disk (``cache=True``, in ``__pycache__`` next to this
file).
"""

import numpy as np
from numba import njit

FOUR_PI = np.float32(4 * np.pi)


@njit(cache=True)
def _bilinear(out: np.ndarray, lut: np.ndarray, row: int, column: int, fy: np.float32, fx: np.float32) -> None:
    """out[λ] = lut (rows, columns, nλ) filtered at the texel (row + fy, column + fx).

    Lerps a + f(b − a) along the columns, then along the rows.
    """
    for l in range(out.shape[0]):
        low = lut[row, column, l] + (lut[row, column + 1, l] - lut[row, column, l]) * fx
        high = lut[row + 1, column, l] + (lut[row + 1, column + 1, l] - lut[row + 1, column, l]) * fx
        out[l] = low + (high - low) * fy


@njit(cache=True, nogil=True)
def bilinear_lookups(lut: np.ndarray, row: np.ndarray, column: np.ndarray, fy: np.ndarray, fx: np.ndarray,
                     scale: np.ndarray) -> np.ndarray:
    """Bilinear lookups of ``lut`` at m texels, each times ``scale``.

    Lowest ``row``, ``column``, fractions ``fy``, ``fx``: ``_bilinear``.

    Parameters
    ----------
    lut : numpy.ndarray
        The table, float32, shape (rows, columns, nλ).
    row, column : numpy.ndarray
        Lowest texel indices (intp), shape (m,).
    fy, fx : numpy.ndarray
        Fractions toward the next row and column, float32, shape (m,).
    scale : numpy.ndarray
        Factor per lookup, float32, shape (m,).

    Returns
    -------
    numpy.ndarray
        Float32, shape (m, nλ).
    """
    out = np.empty((row.shape[0], lut.shape[-1]), np.float32)
    for i in range(row.shape[0]):
        _bilinear(out[i], lut, row[i], column[i], fy[i], fx[i])
        for l in range(out.shape[1]):
            out[i, l] *= scale[i]
    return out


@njit(cache=True, nogil=True)
def trilinear_lookups(volume: np.ndarray, depth: np.ndarray, row: np.ndarray, column: np.ndarray, fz: np.ndarray,
                      fy: np.ndarray, fx: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Trilinear lookups of ``volume`` at m texels, each times ``scale``.

    The lerp a + f(b − a) by ``fz`` between the bilinear lookups of slices ``depth`` and ``depth`` + 1 (so
    along the columns, the rows, then the slices).

    Parameters
    ----------
    volume : numpy.ndarray
        The froxels, float32, shape (slices, rows, columns, nλ).
    depth, row, column : numpy.ndarray
        Lowest texel indices (intp), shape (m,).
    fz, fy, fx : numpy.ndarray
        Fractions toward the next slice, row and column, float32, shape (m,).
    scale : numpy.ndarray
        Factor per lookup, float32, shape (m,).

    Returns
    -------
    numpy.ndarray
        Float32, shape (m, nλ).
    """
    out = np.empty((row.shape[0], volume.shape[-1]), np.float32)
    low, high = np.empty(volume.shape[-1], np.float32), np.empty(volume.shape[-1], np.float32)
    for i in range(row.shape[0]):
        _bilinear(low, volume[depth[i]], row[i], column[i], fy[i], fx[i])
        _bilinear(high, volume[depth[i] + 1], row[i], column[i], fy[i], fx[i])
        for l in range(out.shape[1]):
            out[i, l] = (low[l] + (high[l] - low[l]) * fz[i]) * scale[i]
    return out


@njit(cache=True, nogil=True, error_model="numpy")
def scattered_luminance(lost: np.ndarray, dt: np.ndarray, density: np.ndarray, extinction: np.ndarray,
                        scattering: np.ndarray, angular: np.ndarray | None, sun: tuple, sun_visible: np.ndarray,
                        multiple: tuple | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The march of k rays: radiance L, transmittance T and the paper's L_f (module docstring).

    L in sr⁻¹ per unit solar irradiance; L_f is Eq. 8, the march of σ_s with a unit source. Returns (L, T,
    L_f), each (k, nλ) float32.

    Arguments, all float32 but the texel indices (intp):

    - ``lost`` (k, n, nλ): e^{−σ_t dt} − 1 per step; ``dt`` (k, n) m;
    - ``density`` (k, n, P) ρ_p per step; ``extinction``, ``scattering`` (P, nλ) βex and βsc per profile
      (m⁻¹ at unit density);
    - ``angular`` (k, P, nλ) B_p(ν) per ray (m⁻¹ sr⁻¹), or None for the isotropic σ_s/4π;
    - ``sun``: (LUT (rows, columns, nλ), row (k, n), column (k, n), fy (k, n), fx (k, n)), the
      transmittance LUT and each sample's lowest texel and fractions; ``sun_visible`` (k, n) 1 or 0;
    - ``multiple``: the same tuple for the multiple-scattering LUT, or None (Ψ_ms = 0).

    Each loop over λ touches few arrays, so that LLVM vectorises it (few runtime alias checks).
    """
    k, n, n_lambda = lost.shape
    profiles = density.shape[2]
    radiance = np.zeros((k, n_lambda), np.float32)
    transmittance = np.ones((k, n_lambda), np.float32)
    scattered = np.zeros((k, n_lambda), np.float32)
    # one contiguous array each (rows of a 2-D array would be strided for numba, and not vectorised)
    sigma_t, sigma_s, phased, lookup, source, weight = [np.empty(n_lambda, np.float32) for _ in range(6)]
    sun_lut, sun_row, sun_column, sun_fy, sun_fx = sun
    one = np.float32(1)
    for i in range(k):
        for s in range(n):
            sigma_t[:] = 0
            sigma_s[:] = 0
            phased[:] = 0
            for p in range(profiles):                      # Σ_p ρ_p x_p, p in order
                rho = density[i, s, p]
                for l in range(n_lambda):
                    sigma_t[l] += rho * extinction[p, l]
                for l in range(n_lambda):
                    sigma_s[l] += rho * scattering[p, l]
                if angular is not None:
                    for l in range(n_lambda):
                        phased[l] += rho * angular[i, p, l]
            if angular is None:
                for l in range(n_lambda):
                    phased[l] = sigma_s[l] / FOUR_PI
            _bilinear(lookup, sun_lut, sun_row[i, s], sun_column[i, s], sun_fy[i, s], sun_fx[i, s])
            visible = sun_visible[i, s]
            for l in range(n_lambda):
                source[l] = phased[l] * (lookup[l] * visible)
            if multiple is not None:
                _bilinear(lookup, multiple[0], multiple[1][i, s], multiple[2][i, s], multiple[3][i, s],
                          multiple[4][i, s])
                for l in range(n_lambda):
                    source[l] += sigma_s[l] * lookup[l]
            step = dt[i, s]
            for l in range(n_lambda):
                loss = lost[i, s, l]
                weight[l] = (-loss / sigma_t[l] if sigma_t[l] * step > 0 else step) * transmittance[i, l]
                transmittance[i, l] *= loss + one
            for l in range(n_lambda):
                radiance[i, l] += weight[l] * source[l]
            for l in range(n_lambda):
                scattered[i, l] += weight[l] * sigma_s[l]
    return radiance, transmittance, scattered
