"""Quadrature rules shared by the numpy models and the fast integrator."""

import numpy as np


def cumulative_matrix(nodes: np.ndarray) -> np.ndarray:
    """Matrix of the integrals from −1 to each node of the Lagrange basis of the nodes.

    A[j, k] = ∫_{−1}^{x_j} ℓ_k(x) dx for the Lagrange basis ℓ_k of the nodes x on [−1, 1], so that
    ∫_{−1}^{x_j} f ≈ Σ_k A[j, k] f(x_k), exact for polynomials of degree < len(nodes).

    Parameters
    ----------
    nodes : numpy.ndarray
        Distinct nodes x_k in [−1, 1], dimensionless, shape (n,).

    Returns
    -------
    numpy.ndarray
        A, dimensionless, shape (n, n).
    """
    legendre = np.polynomial.legendre
    basis = np.linalg.inv(legendre.legvander(nodes, len(nodes) - 1))   # column k: Legendre series of ℓ_k
    return legendre.legval(nodes, legendre.legint(basis, lbnd=-1, axis=0)).T
