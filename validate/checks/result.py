"""The record every self-validation check returns, and the timer that fills in its seconds."""

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

VARIANTS = ("quick", "full")
"""The variants of every check: "quick" for CI, "full" for a closer look."""
STANDARD_ERRORS = 3.0
"""The Monte Carlo allowance of ``agreement``: this many standard errors."""


def agreement(got: np.ndarray, stderr: np.ndarray, expected: np.ndarray, tolerance: float) -> float:
    """Agreement figure max |got − expected| / (tolerance·expected + 3σ).

    ≤ 1 where every value agrees within the relative ``tolerance`` plus :data:`STANDARD_ERRORS` standard
    errors.

    Parameters
    ----------
    got : numpy.ndarray
        The Monte Carlo values, any shape, in any units.
    stderr : numpy.ndarray
        Their standard errors σ, same shape and units.
    expected : numpy.ndarray
        The values they should have, same shape and units, > 0.
    tolerance : float
        The relative tolerance (dimensionless).

    Returns
    -------
    float
        The largest ratio over all values, dimensionless.
    """
    return float(np.max(np.abs(got - expected) / (tolerance * expected + STANDARD_ERRORS * stderr)))


@dataclass(frozen=True)
class CheckResult:
    """One check's outcome.

    ``figure`` (what ``figure_name`` says, unit included) against ``tolerance``; it passes when the
    figure is finite and ≤ the tolerance. ``compares`` says what is compared with what; ``details``
    holds the per-case numbers (JSON-ready).
    """

    name: str
    compares: str
    figure_name: str
    figure: float
    tolerance: float
    seconds: float = 0.0
    details: dict[str, Any] = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        """Whether the figure is finite and ≤ the tolerance."""
        return math.isfinite(self.figure) and self.figure <= self.tolerance

    def line(self) -> str:
        """The check's line in ``skyref validate``'s output."""
        verdict = "PASS" if self.passed else "FAIL"
        return (f"{self.name:<24} {self.figure_name} = {self.figure:.3g} (tolerance {self.tolerance:.3g})"
                f"  {verdict}  {self.seconds:.1f} s")

    def to_json(self) -> dict[str, Any]:
        """Every field and ``passed``, as the check's entry of ``validation.json``."""
        return {**asdict(self), "passed": self.passed}


Check = Callable[[str], CheckResult]
"""A check: called with the variant ("quick" or "full"), returns its record."""


def timed(check: Check, variant: str) -> CheckResult:
    """Run ``check`` for ``variant`` and record its wall-clock seconds.

    Parameters
    ----------
    check : Check
        The check.
    variant : str
        "quick" or "full".

    Returns
    -------
    CheckResult
        Its record with ``seconds`` set (s).
    """
    start = time.perf_counter()
    result = check(variant)
    return replace(result, seconds=time.perf_counter() - start)
