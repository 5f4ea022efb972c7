"""What a polarised reference costs: its time and noise against the scalar render of the same Case.

Run from the repository root::

    .venv/bin/python benchmarks/polarisation.py                # the hard-skies benchmark's Cases
    .venv/bin/python benchmarks/polarisation.py --only 1 3 --spp 4096

The Cases are ``hard_skies.CASES`` (the clear day, haze, twilight, Mars and the aerial terrain), each
rendered by the fast integrator twice in the same process, scalar and polarised (``Case.polarized``),
with the same seed, samples and passes, on one Dr.Jit thread, each after its kernels are compiled
(``scenes.render.compile_kernels``). Per Case it prints both renders' seconds and their ratio, the
noise floor of the intensity of each (``validate.metrics.rrmse_noise_floor`` over the scored pixels,
as ``hard_skies.py``), the polarised render's floor of Q and U, √Σ(σ_Q² + σ_U²)/√ΣI², and the
relative efficiency of its intensity, (t·floor²)_scalar / (t·floor²)_polarised: the share of the
scalar render's samples per second an equally precise polarised intensity gets.
"""

import argparse
import dataclasses
import sys

import numpy as np

from hard_skies import CASES, hard_case
from skyref.scenes.render import compile_kernels, render_case
from skyref.validate.metrics import rrmse_noise_floor


def linear_floor(rendered, scored: np.ndarray) -> float:
    """√Σ(σ_Q² + σ_U²)/√ΣI² over ``scored`` pixels and channels of a polarised render, dimensionless.

    Parameters
    ----------
    rendered : Rendered
        A polarised render (AOVs ``S1``, ``S2``).
    scored : numpy.ndarray
        (H, W) bool.

    Returns
    -------
    float
        The floor.
    """
    noise = sum(np.sum(rendered.aovs[name][1][scored] ** 2) for name in ("S1", "S2"))
    return float(np.sqrt(noise / np.sum(rendered.radiance[scored] ** 2)))


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark (module docstring).

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: the command line's).

    Returns
    -------
    int
        0.
    """
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--width", type=int, default=64)
    parser.add_argument("--height", type=int, default=32)
    parser.add_argument("--spp", type=int, default=1024)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--mode", default="rgb", choices=["rgb", "spectral"])
    parser.add_argument("--only", nargs="*", type=int, help="indices of hard_skies.CASES to run (default: all)")
    args = parser.parse_args(argv)
    print(f"polarised vs scalar: {args.width}x{args.height}, {args.spp} spp, seed {args.seed}, {args.mode}, fast, "
          "one Dr.Jit thread")
    print(f"{'sky':<38} {'scalar s':>8} {'polar. s':>8} {'x':>5} {'floor I':>8} {'polar.':>8} {'Q,U':>8} "
          f"{'efficiency':>10}")
    for index in args.only if args.only is not None else range(len(CASES)):
        case, scored = hard_case(index, args.width, args.height, args.mode)
        renders = []
        for polarized in (False, True):
            chosen = dataclasses.replace(case, polarized=polarized)
            compile_kernels(chosen, "fast")
            renders.append(render_case(chosen, args.spp, "fast", seed=args.seed))
        seconds = [r.record["seconds"] for r in renders]
        floors = [rrmse_noise_floor(r.radiance, r.stderr, scored) for r in renders]
        efficiency = seconds[0] * floors[0] ** 2 / (seconds[1] * floors[1] ** 2)
        print(f"{CASES[index][0]:<38} {seconds[0]:8.1f} {seconds[1]:8.1f} {seconds[1] / seconds[0]:5.2f} "
              f"{floors[0]:8.4f} {floors[1]:8.4f} {linear_floor(renders[1], scored):8.4f} {efficiency:10.2f}",
              flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
