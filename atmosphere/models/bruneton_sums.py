"""The sums over each scattering texel's ray in Bruneton's precomputation, compiled with numba.

``bruneton_tables`` integrates every texel of the scattering tables along its ray with the
implementation's trapezoid (``ComputeSingleScattering``, ``ComputeMultipleScattering``): for a block
of K view cosines at one radius it prepares, per sample i of a ray, a row of the table the texels
look up (``rows`` (K, I, N, nλ): the transmittance table's row at the sample's radius, or the
scattering density's (ν, μs) plane at its (r, μ), already times the trapezoid weight and the view
transmittance), and per texel m and sample the position of its lookup in that row. These loops do
the lookups and the sum over the samples, for every wavelength at once:

- ``bilinear_sample_sums``: out[k, m] = Σ_i bilinear(rows[k, i], (a, f_a)[k, m], (b, f_b)[k, m, i])
  in a row flattened with ``stride`` entries per a (the density's ν, then μs);
- ``linear_sample_sums``: out[k, p, m] = Σ_i density[k, i, p]·scale[k, m, i]·linear(rows[k, i],
  (b, f_b)[k, m, i]) (the sun's transmittance along μs, times the sun's visibility and each density
  profile p at the sample).

Float32 throughout, accumulated per texel in the order of the samples (the loops run over the
samples outside the texels, so that each sample's row stays in cache); equal to a sparse-matrix
product of the same weights to float32 rounding (``tests/atmosphere/models/test_bruneton.py`` checks
the tables against the implementation's sums). They release the GIL (``nogil``), so the radii run on a
thread per core, and are compiled on first use and cached on disk (``cache=True``).
"""

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def bilinear_sample_sums(rows: np.ndarray, a: np.ndarray, f_a: np.ndarray, b: np.ndarray, f_b: np.ndarray,
                         stride: int) -> np.ndarray:
    """Sums over each ray's samples of per-sample rows interpolated bilinearly, (K, M, nλ) float32.

    Σ_i over the samples of rows (K, I, N, nλ) interpolated bilinearly at (a + f_a) (K, M) texels of
    ``stride`` entries and (b + f_b) (K, M, I) within them.

    Parameters
    ----------
    rows : numpy.ndarray
        Per-sample rows, float32, shape (K, I, N, nλ).
    a, f_a : numpy.ndarray
        Texel index (int32) and fraction (float32) along the outer axis, shape (K, M).
    b, f_b : numpy.ndarray
        Index (int32) and fraction (float32) within the texel, shape (K, M, I).
    stride : int
        Entries per outer texel in a row.

    Returns
    -------
    numpy.ndarray
        The sums, float32, shape (K, M, nλ).
    """
    n_k, n_i, _, n_l = rows.shape
    n_m = a.shape[1]
    out = np.zeros((n_k, n_m, n_l), np.float32)
    for k in range(n_k):
        for i in range(n_i):                # one sample's row (N·nλ floats) stays in cache for all texels
            row = rows[k, i]
            for m in range(n_m):
                g, h = f_a[k, m], f_b[k, m, i]
                w00, w01, w10, w11 = (1 - g) * (1 - h), (1 - g) * h, g * (1 - h), g * h
                c = a[k, m] * stride + b[k, m, i]
                for l in range(n_l):
                    out[k, m, l] += (w00 * row[c, l] + w01 * row[c + 1, l]
                                     + w10 * row[c + stride, l] + w11 * row[c + stride + 1, l])
    return out


@njit(cache=True, nogil=True)
def linear_sample_sums(rows: np.ndarray, b: np.ndarray, f_b: np.ndarray, scale: np.ndarray,
                       density: np.ndarray) -> np.ndarray:
    """Sums over each ray's samples of density × scale × rows interpolated linearly, (K, P, M, nλ) float32.

    Σ_i over the samples of density (K, I, P) × scale (K, M, I) × rows (K, I, N, nλ) interpolated linearly at
    (b + f_b) (K, M, I).

    Parameters
    ----------
    rows : numpy.ndarray
        Per-sample rows, float32, shape (K, I, N, nλ).
    b, f_b : numpy.ndarray
        Index (int32) and fraction (float32) in the row, shape (K, M, I).
    scale : numpy.ndarray
        Factor per texel and sample (the sun's visibility), float32, shape (K, M, I).
    density : numpy.ndarray
        Each density profile at the samples, float32, shape (K, I, P).

    Returns
    -------
    numpy.ndarray
        The sums, float32, shape (K, P, M, nλ).
    """
    n_k, n_i, _, n_l = rows.shape
    n_m, n_p = b.shape[1], density.shape[2]
    out = np.zeros((n_k, n_p, n_m, n_l), np.float32)
    value = np.empty(n_l, np.float32)
    for k in range(n_k):
        for i in range(n_i):                # one sample's row (N·nλ floats) stays in cache for all texels
            row = rows[k, i]
            for m in range(n_m):
                h, s = f_b[k, m, i], scale[k, m, i]
                c = b[k, m, i]
                for l in range(n_l):
                    value[l] = s * ((1 - h) * row[c, l] + h * row[c + 1, l])
                for p in range(n_p):
                    d = density[k, i, p]
                    for l in range(n_l):
                        out[k, p, m, l] += d * value[l]
    return out
