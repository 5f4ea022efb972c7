"""Array namespaces for the kernels written once.

The kernels are the density profiles, phase functions, planet geometry and camera mappings.

A kernel takes a namespace ``xp`` first and uses only its functions and Python arithmetic:
:data:`NUMPY` (float64, the physics API and the sky models) or :func:`drjit_namespace`
(Dr.Jit, float32 in Mitsuba's llvm variants: the Mitsuba plugins, sensors and the fast integrator).

- ``exp``, ``sqrt``, ``sinh``, ``asinh``, ``clip``, ``sin``, ``cos``, ``atan2``, ``minimum``, ``maximum``,
  ``hypot``, ``copysign``: elementwise, as in numpy; ``where(condition, a, b)``: numpy's where (Dr.Jit's select);
- ``index(x, n)``: ⌊x⌋ clipped to [0, n − 1] as an integer array; ``take(table, index)``: the
  columns of the rows ``index`` of a numpy (N, 3) table, as a tuple of three arrays;
- ``full(like, value)``: an array of ``like``'s shape (and type) filled with ``value``;
- ``wide(x)``: x in float64 (Dr.Jit's Float64; numpy's arrays already are);
- ``interval(nodes, x)``: the index i of the interval [nodes[i], nodes[i+1]) holding x, clipped to
  [0, n − 2], for an increasing numpy table ``nodes`` of n ≥ 2 values (a binary search);
  ``lookup(table, i)``: the float64 values of a numpy table at the indices i;
- ``interp(x, xs, ys)``: the piecewise-linear function through the points (xs, ys) (a short
  Python table, xs increasing, ys ≥ 0), held constant beyond the first and the last point.
"""

from functools import cache
from types import SimpleNamespace
from typing import Sequence

import numpy as np


def _numpy_full(like: np.ndarray, value: float) -> np.ndarray:
    """A float64 array of ``like``'s shape filled with ``value``."""
    return np.full(np.shape(like), value, dtype=float)


def _numpy_index(x: np.ndarray, n: int) -> np.ndarray:
    """⌊x⌋ clipped to [0, n − 1], as an integer array."""
    return np.clip(np.floor(x), 0, n - 1).astype(np.intp)


def _numpy_interval(nodes: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The index i of the interval [nodes[i], nodes[i+1]) holding x, clipped to [0, n − 2]."""
    return np.clip(np.searchsorted(nodes, x, side="right") - 1, 0, len(nodes) - 2)


def _numpy_take(table: np.ndarray, index: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The three columns of the rows ``index`` of an (N, 3) table."""
    return table[index, 0], table[index, 1], table[index, 2]


#: The array namespace for numpy (float64).
NUMPY = SimpleNamespace(exp=np.exp, sqrt=np.sqrt, sinh=np.sinh, asinh=np.arcsinh, clip=np.clip,
                        full=_numpy_full, interp=np.interp, sin=np.sin, cos=np.cos, atan2=np.arctan2,
                        minimum=np.minimum, maximum=np.maximum, hypot=np.hypot,
                        copysign=np.copysign, wide=lambda x: np.asarray(x, dtype=np.float64),
                        interval=_numpy_interval, lookup=lambda table, i: np.asarray(table, dtype=np.float64)[i],
                        where=np.where, index=_numpy_index, take=_numpy_take)


@cache
def drjit_namespace() -> SimpleNamespace:
    """The array namespace over Dr.Jit (float32 in Mitsuba's llvm variants).

    Dr.Jit is imported on the first call; the namespace is built once and cached. Each function works
    on Dr.Jit arrays of its argument's type.

    Returns
    -------
    types.SimpleNamespace
        The functions of the module docstring, over Dr.Jit arrays.
    """
    import drjit as dr

    def full(like, value: float):
        return dr.full(type(like), value, dr.width(like))

    def interp(x, xs: Sequence[float], ys: Sequence[float]):
        """The piecewise-linear function through (xs, ys), branchless.

        The first value plus each segment's rise times the clamped fraction of the segment below x,
        ρ = y₀ + Σ_i (y_{i+1} − y_i)·clip((x − x_i)/(x_{i+1} − x_i), 0, 1), clipped to [0, max y]:
        float32 sums must not pass the table's peak (the majorant's).
        """
        y = full(x, ys[0])
        for i in range(len(xs) - 1):
            y += (ys[i + 1] - ys[i]) * dr.clip((x - xs[i]) / (xs[i + 1] - xs[i]), 0.0, 1.0)
        return dr.clip(y, 0.0, max(ys))

    def hypot(a, b):
        """√(a² + b²) without Dr.Jit's guard against overflow.

        Planet-scale lengths (≤ 1e8 m, squares ≤ 1e16 m² against float32's 3e38) never need the
        guard, which costs a division.
        """
        return dr.sqrt(a * a + b * b)

    def index(x, n: int):
        return dr.uint32_array_t(type(x))(dr.clip(dr.floor(x), 0, n - 1))

    def wide(x):
        return dr.float64_array_t(type(x))(x)

    def lookup(table: np.ndarray, i):
        Float64 = dr.float64_array_t(type(i))
        return dr.gather(Float64, Float64(np.asarray(table, dtype=np.float64)), i)

    def interval(nodes: np.ndarray, x):
        """The first index k ≥ 1 with nodes[k] > x (a binary search over [1, n − 1]), minus one."""
        Float64 = dr.float64_array_t(type(x))
        table = Float64(np.asarray(nodes, dtype=np.float64))
        n = len(nodes)
        k = dr.binary_search(1, n - 1, lambda k: dr.gather(Float64, table, k) <= x)
        return dr.clip(k, 1, n - 1) - 1

    def take(table: np.ndarray, i) -> tuple:
        Float = dr.float32_array_t(type(i))
        columns = np.ascontiguousarray(table.T, dtype=np.float32)
        return tuple(dr.gather(Float, Float(column), i) for column in columns)

    return SimpleNamespace(exp=dr.exp, sqrt=dr.sqrt, sinh=dr.sinh, asinh=dr.asinh, clip=dr.clip,
                           full=full, interp=interp, sin=dr.sin, cos=dr.cos, atan2=dr.atan2,
                           minimum=dr.minimum, maximum=dr.maximum, hypot=hypot,
                           copysign=dr.copysign, wide=wide, interval=interval, lookup=lookup, where=dr.select,
                           index=index, take=take)
