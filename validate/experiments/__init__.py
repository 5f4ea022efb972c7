"""The research experiments of ``skyref experiment NAME``, one module each.

Each module has ``NAME``, ``TITLE``, ``SETTINGS`` (variant → what it renders) and
``run(cache, variant, progress) -> ExperimentResult`` (``result``): it renders what it needs
through ``cache``, the reference cache of the output folder (``sky.reference_cache``), and
``run_experiment`` times it and writes its figures and JSON into ``output/experiments/`` (``result.write_result``),
where the HTML report finds them (``validate.experiments.report``). The variants are "full"
and "quick", a tiny-resolution one.

The modules are imported only when run, so that the command line starts fast.
"""

import importlib
import time
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

from skyref.errors import InputError

if TYPE_CHECKING:
    from skyref.validate.experiments.result import ExperimentResult

#: experiment name → its module in this package, in the order the report shows them.
EXPERIMENTS = {"scattering-orders": "scattering_orders", "spectral-vs-rgb": "spectral_vs_rgb",
               "ozone": "ozone", "other-planets": "other_planets",
               "phase-functions": "phase_functions", "scalar-vs-vector": "scalar_vs_vector"}


def experiment_module(name: str) -> ModuleType:
    """The module of experiment ``name``.

    Parameters
    ----------
    name : str
        A key of :data:`EXPERIMENTS`.

    Returns
    -------
    ModuleType
        The imported module.

    Raises
    ------
    InputError
        If ``name`` is not an experiment.
    """
    if name not in EXPERIMENTS:
        raise InputError("experiment", name, f"must be one of {', '.join(EXPERIMENTS)}")
    return importlib.import_module(f"{__name__}.{EXPERIMENTS[name]}")


def run_experiment(name: str, output: str | Path, quick: bool = False,
                   progress: Callable[[str], None] = lambda line: None,
                   deterministic: bool = True) -> tuple["ExperimentResult", Path]:
    """Run experiment ``name`` (its quick variant if ``quick``) into the folder ``output`` (created if missing).

    Parameters
    ----------
    name : str
        A key of :data:`EXPERIMENTS`.
    output : str or Path
        The output folder.
    quick : bool
        Run the quick variant.
    progress : callable
        Gets each line of progress.
    deterministic : bool
        False renders the missing references on every Dr.Jit thread.

    Returns
    -------
    tuple of (ExperimentResult, Path)
        Its result, with the run's wall time (s), and the path of its JSON.

    Raises
    ------
    InputError
        If ``name`` is not an experiment.
    """
    from skyref.validate.experiments.result import write_result
    from skyref.validate.experiments.sky import reference_cache

    module = experiment_module(name)
    output = Path(output)
    output.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    result = module.run(reference_cache(output, deterministic), "quick" if quick else "full", progress)
    result.seconds = time.perf_counter() - start
    return result, write_result(output, result)
