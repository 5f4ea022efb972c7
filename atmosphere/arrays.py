"""Array namespaces for the kernels written once (density profiles, phase functions, camera mappings).

A kernel takes a namespace ``xp`` first and uses only its functions and Python arithmetic:
:data:`NUMPY` (float64, the physics API and the sky models) or :func:`drjit_namespace`
(Dr.Jit, float32 in Mitsuba's llvm variants: the Mitsuba plugins, sensors and the fast integrator).

- ``exp``, ``sqrt``, ``sinh``, ``asinh``, ``clip``, ``sin``, ``cos``, ``atan2``, ``minimum``: elementwise,
  as in numpy; ``where(condition, a, b)``: numpy's where (Dr.Jit's select);
- ``index(x, n)``: ⌊x⌋ clipped to [0, n − 1] as an integer array; ``take(table, index)``: the
  columns of the rows ``index`` of a numpy (N, 3) table, as a tuple of three arrays;
- ``full(like, value)``: an array of ``like``'s shape (and type) filled with ``value``;
- ``interp(x, xs, ys)``: the piecewise-linear function through the points (xs, ys) (a short
  Python table, xs increasing, ys ≥ 0), held constant beyond the first and the last point.
"""

from functools import cache
from types import SimpleNamespace
from typing import Sequence

import numpy as np


def _numpy_full(like: np.ndarray, value: float) -> np.ndarray:
    return np.full(np.shape(like), value, dtype=float)


def _numpy_index(x: np.ndarray, n: int) -> np.ndarray:
    return np.clip(np.floor(x), 0, n - 1).astype(np.intp)


def _numpy_take(table: np.ndarray, index: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return table[index, 0], table[index, 1], table[index, 2]


#: The array namespace for numpy (float64).
NUMPY = SimpleNamespace(exp=np.exp, sqrt=np.sqrt, sinh=np.sinh, asinh=np.arcsinh, clip=np.clip,
                        full=_numpy_full, interp=np.interp, sin=np.sin, cos=np.cos, atan2=np.arctan2,
                        minimum=np.minimum, where=np.where, index=_numpy_index, take=_numpy_take)


@cache
def drjit_namespace() -> SimpleNamespace:
    """The array namespace over Dr.Jit (float32 in Mitsuba's llvm variants)."""
    import drjit as dr

    def full(like, value: float):
        return dr.full(type(like), value, dr.width(like))

    def interp(x, xs: Sequence[float], ys: Sequence[float]):
        """The first value plus each segment's rise times the clamped fraction of the segment
        below x, ρ = y₀ + Σ_i (y_{i+1} − y_i)·clip((x − x_i)/(x_{i+1} − x_i), 0, 1) (branchless),
        clipped to [0, max y]: float32 sums must not pass the table's peak (the majorant's)."""
        y = full(x, ys[0])
        for i in range(len(xs) - 1):
            y += (ys[i + 1] - ys[i]) * dr.clip((x - xs[i]) / (xs[i + 1] - xs[i]), 0.0, 1.0)
        return dr.clip(y, 0.0, max(ys))

    def index(x, n: int):
        return dr.uint32_array_t(type(x))(dr.clip(dr.floor(x), 0, n - 1))

    def take(table: np.ndarray, i) -> tuple:
        Float = dr.float32_array_t(type(i))
        columns = np.ascontiguousarray(table.T, dtype=np.float32)
        return tuple(dr.gather(Float, Float(column), i) for column in columns)

    return SimpleNamespace(exp=dr.exp, sqrt=dr.sqrt, sinh=dr.sinh, asinh=dr.asinh, clip=dr.clip,
                           full=full, interp=interp, sin=dr.sin, cos=dr.cos, atan2=dr.atan2,
                           minimum=dr.minimum, where=dr.select, index=index, take=take)
