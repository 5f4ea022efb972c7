"""Efficiency of the fast integrator against stock ``volpathmis``: 1/(relative MSE × seconds).

Run from the repository root::

    .venv/bin/python benchmarks/efficiency.py --quick --modes rgb --suns 30 5   # a few minutes
    .venv/bin/python benchmarks/efficiency.py                                  # 256x128, rgb+spectral, 30/5/-2
    .venv/bin/python benchmarks/efficiency.py --memory                         # + peak memory, 1024x512 spectral
    .venv/bin/python benchmarks/efficiency.py --hard --modes rgb --width 128 --height 64 --reference-spp 2048

``--hard`` adds the hard skies (``HARD``: thick haze T = 5 and 10 at sun 20°,
twilight at −4°, Mars at 2°; preset ground albedo, black for the clear ones as below) and renders
each configuration with ``fast``, with ``fast-density`` (the σs·T density distance proposal) and with
volpathmis, printing fast's efficiency ratio over each; ``--density`` times ``fast-density`` without
the hard skies.

Every configuration (mode × sun elevation) is a latlong ``earth-bruneton`` Case, observer
at 2 m, black ground (``atmosphere.with_albedo(0.0)``: the fast integrator lights no
ground), ``max_depth`` 16. Per configuration, in this one process:

- The long reference: a ``--reference-spp`` render with the FAST integrator (its own seed,
  sharing no pass with the timed renders). The fast integrator is chosen because it is the
  cheaper way to a low-noise image: the same reference quality with volpathmis would cost
  the efficiency ratio (≥ 10-20×) more time. Both integrators are unbiased estimators of the
  same radiance, so the reference serves both; a bias of either would show up as a relative
  MSE well above the one its own standard error predicts (the ``self`` column).
- One timed render with each integrator (``--spp-fast``, ``--spp-stock``, default 256: four
  passes of the production size 64, ``DEFAULT_PASS_SPP``; the sensors' stratified sampler
  stratifies within a pass, so smaller passes would understate what a reference gets), after
  a warm-up pass of the same size and Case (``scenes.render.compile_kernels``), so Dr.Jit's
  kernel compilation is not timed.
  Seconds are the render record's (scene build + passes; renders run on one Dr.Jit thread,
  ``scenes.render.single_thread``).
- Relative MSE over pixels and channels with non-negligible reference radiance
  (ref > ``REL_FLOOR`` × the channel's 99th percentile, which leaves out the nearly black
  views of the black ground through a few metres of air, and the reference's relative standard
  error below ``MAX_REF_NOISE``): mean of ((x − ref)/ref)² − (stderr_ref/ref)². The reference's
  noise adds its variance to every squared difference; subtracting its estimate
  (stderr_ref²) keeps a finite reference from flattening the ratio (without it both relative
  MSEs are bounded below by the reference's and the ratio tends to 1).
- Efficiency = 1/(relMSE × seconds), and the ratio fast/stock; the goal is ≥ 20× at 30°
  and ≥ 10× at 5° (no goal at −2°). Samples/s = pixels × spp / seconds.

Machines are noisy; the efficiency ratio is measured in one process, the two renders back
to back, so it is comparable between machines, the seconds are not.

``--memory``: the peak resident memory (``ru_maxrss``) of a 1024×512 spectral render with
``--memory-spp`` samples per pixel (passes of up to ``--memory-pass-spp``) per integrator,
each in a child process of its own so nothing else in this process counts; the budget is
4 GiB. Peak memory grows with pixels × samples per pass (the wavefront), not with the
number of passes. The default (16 spp in passes of 4) is quick but measures 4-spp passes;
``--memory-spp 256 --memory-pass-spp 64`` measures the production pass size
(``DEFAULT_PASS_SPP``, a 33M-sample wavefront), which takes much longer.
"""

import argparse
import math
import resource
import subprocess
import sys
import time

import numpy as np

from skyref.atmosphere.presets import load_atmosphere
from skyref.scenes.case import Case
from skyref.scenes.render import DEFAULT_PASS_SPP, compile_kernels, render_case

#: Path depth of every render, the same for both integrators so that they estimate the same truncated sum.
MAX_DEPTH = 16
#: Sun elevation (deg) → the efficiency ratio fast/stock the clear sky must reach.
GOALS = {30.0: 20.0, 5.0: 10.0}
#: Pixels/channels below this fraction of the channel's 99th percentile are left out of the relative MSE: the
#: nearly black views of the black ground through a few metres of air.
REL_FLOOR = 1e-2
#: Pixels/channels whose reference relative standard error is at least this are left out: too noisy to score.
MAX_REF_NOISE = 0.2
#: The peak memory budget of a 1024×512 spectral render (GiB).
MEMORY_BUDGET_GIB = 4.0


#: The hard skies: (label, preset, turbidity, sun elevation (deg)), the preset's ground albedo.
HARD = [("haze T=5", "earth-preetham", 5.0, 20.0), ("haze T=10", "earth-preetham", 10.0, 20.0),
        ("twilight", "earth-bruneton", None, -4.0), ("mars", "mars", None, 2.0)]
#: The timed integrators: fast, then what it is compared with.
TIMED = (("fast", "fast", 1), ("density", "fast-density", 3), ("stock", "volpathmis", 2))


def case_for(mode: str, sun_deg: float, width: int, height: int, preset: str | None = None,
             turbidity: float | None = None) -> Case:
    """A hard sky of ``HARD`` with its preset's albedo, or (``preset`` None) the clear black-ground one.

    Parameters
    ----------
    mode : str
        "rgb" or "spectral".
    sun_deg : float
        Sun elevation (deg).
    width, height : int
        The latlong image's size (pixels).
    preset : str, optional
        The preset; None: clear earth-bruneton over a black ground.
    turbidity : float, optional
        The preset's turbidity.

    Returns
    -------
    Case
        A latlong Case from 2 m.
    """
    atmosphere = load_atmosphere(preset or "earth-bruneton", turbidity)
    if preset is None:
        atmosphere = atmosphere.with_albedo(0.0)
    return Case(atmosphere, math.radians(sun_deg), observer_altitude=2.0,
                camera={"projection": "latlong", "width": width, "height": height}, mode=mode)


def relative_mse(x: np.ndarray, ref: np.ndarray, ref_stderr: np.ndarray, mask: np.ndarray) -> float:
    """Relative MSE, mean over ``mask`` of ((x − ref)/ref)² − (stderr_ref/ref)²: the reference's noise removed.

    Parameters
    ----------
    x, ref, ref_stderr : numpy.ndarray
        The timed render, the reference and its standard error, (H, W, 3), same units.
    mask : numpy.ndarray
        (H, W, 3) bool, the pixels/channels scored (``significant``).

    Returns
    -------
    float
        Dimensionless.
    """
    r = ref[mask]
    return float(np.mean(((x[mask] - r) / r) ** 2 - (ref_stderr[mask] / r) ** 2))


def significant(ref: np.ndarray, ref_stderr: np.ndarray) -> np.ndarray:
    """Pixels/channels with non-negligible radiance and a reference precise enough to score against.

    Parameters
    ----------
    ref, ref_stderr : numpy.ndarray
        The reference and its standard error, (H, W, 3).

    Returns
    -------
    numpy.ndarray
        (H, W, 3) bool: ref > REL_FLOOR × the channel's 99th percentile and stderr < MAX_REF_NOISE × ref.
    """
    peak = np.percentile(ref.reshape(-1, ref.shape[-1]), 99, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return (ref > REL_FLOOR * peak) & (ref_stderr < MAX_REF_NOISE * ref)


def configuration(mode: str, sun: float, args: argparse.Namespace, preset: str | None = None,
                  turbidity: float | None = None) -> dict:
    """One configuration measured: the reference, then each timed integrator (module docstring).

    Parameters
    ----------
    mode : str
        "rgb" or "spectral".
    sun : float
        Sun elevation (deg).
    args : argparse.Namespace
        The command line (sizes, spp, pass size, ``density``).
    preset, turbidity
        As for ``case_for``.

    Returns
    -------
    dict
        The reference's seconds, mask fraction and noise, per integrator its spp, seconds, samples per
        second, relative MSE, ``self`` and efficiency (1/s), and the ratio fast/stock (and over
        fast-density).
    """
    case = case_for(mode, sun, args.width, args.height, preset, turbidity)
    pixels = args.width * args.height
    start = time.perf_counter()
    ref = render_case(case, args.reference_spp, "fast", MAX_DEPTH, seed=1000, pass_spp=args.pass_spp)
    ref_seconds = time.perf_counter() - start
    mask = significant(ref.radiance, ref.stderr)
    out = {"mode": mode, "sun": sun, "ref_seconds": ref_seconds, "mask": float(mask.mean()),
           "ref_noise": float(np.mean((ref.stderr[mask] / ref.radiance[mask]) ** 2))}
    for name, integrator, seed in TIMED if args.density else (TIMED[0], TIMED[2]):
        spp = args.spp_stock if name == "stock" else args.spp_fast
        compile_kernels(case, integrator, MAX_DEPTH, args.pass_spp)
        run = render_case(case, spp, integrator, MAX_DEPTH, seed=seed, pass_spp=args.pass_spp)
        seconds = run.record["seconds"]
        rel = relative_mse(run.radiance, ref.radiance, ref.stderr, mask)
        r = ref.radiance[mask]
        out[name] = {"spp": spp, "seconds": seconds, "sps": pixels * spp / seconds, "relmse": rel,
                     "self": float(np.mean((run.stderr[mask] / r) ** 2)),
                     "efficiency": 1.0 / (rel * seconds) if rel > 0 else math.inf}
    out["ratio"] = out["fast"]["efficiency"] / out["stock"]["efficiency"]
    if "density" in out:
        out["over_density"] = out["fast"]["efficiency"] / out["density"]["efficiency"]
    return out


def memory_child(integrator: str, spp: int, pass_spp: int) -> None:
    """Render a 1024×512 spectral Case; print seconds and this process's peak RSS (GiB).

    Parameters
    ----------
    integrator : str
        "fast" or "volpathmis".
    spp : int
        Samples per pixel.
    pass_spp : int
        Samples per pixel of a pass.
    """
    case = case_for("spectral", 30.0, 1024, 512)
    rendered = render_case(case, spp, integrator, MAX_DEPTH, seed=7, pass_spp=pass_spp)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2 ** 20  # KiB on Linux -> GiB
    print(f"{rendered.record['seconds']:.1f} {peak:.3f}")


def memory(args: argparse.Namespace) -> bool:
    """Print each integrator's peak memory, measured in a child process of its own.

    Parameters
    ----------
    args : argparse.Namespace
        The command line (``memory_spp``, ``memory_pass_spp``).

    Returns
    -------
    bool
        Whether every integrator stayed within :data:`MEMORY_BUDGET_GIB`.
    """
    print(f"\npeak memory (ru_maxrss of a child process): 1024x512 latlong spectral, sun 30 deg, "
          f"{args.memory_spp} spp in passes of <= {args.memory_pass_spp}; budget {MEMORY_BUDGET_GIB:g} GiB")
    ok = True
    for integrator in ("fast", "volpathmis"):
        done = subprocess.run([sys.executable, __file__, "--memory-child", integrator, "--memory-spp",
                               str(args.memory_spp), "--memory-pass-spp", str(args.memory_pass_spp)],
                              capture_output=True, text=True)
        if done.returncode != 0:
            print(f"{integrator:<11} FAILED: {done.stderr.strip().splitlines()[-1:]}")
            ok = False
            continue
        seconds, peak = map(float, done.stdout.split()[-2:])
        verdict = "passes" if peak < MEMORY_BUDGET_GIB else "OVER BUDGET"
        ok &= peak < MEMORY_BUDGET_GIB
        print(f"{integrator:<11} {peak:6.2f} GiB  ({seconds:.1f} s render)  {verdict}", flush=True)
    return ok


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark (module docstring).

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: the command line's).

    Returns
    -------
    int
        The exit status: 1 with ``--strict`` if a goal or the memory budget is missed, else 0.
    """
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--width", type=int, default=256)
    parser.add_argument("--height", type=int, default=128)
    parser.add_argument("--quick", action="store_true", help="64x32 and fewer samples (a smoke test of the numbers)")
    parser.add_argument("--modes", nargs="+", default=["rgb", "spectral"], choices=["rgb", "spectral"])
    parser.add_argument("--suns", nargs="*", type=float, default=[30.0, 5.0, -2.0], help="sun elevations (deg)")
    parser.add_argument("--spp-fast", type=int, default=None, help="timed fast render (default 256; quick 32)")
    parser.add_argument("--spp-stock", type=int, default=None, help="timed volpathmis render (default 256; quick 32)")
    parser.add_argument("--reference-spp", type=int, default=None,
                        help="long fast reference (default 4096; quick 1024)")
    parser.add_argument("--pass-spp", type=int, default=DEFAULT_PASS_SPP)
    parser.add_argument("--memory", action="store_true", help="also the peak memory of a 1024x512 spectral render")
    parser.add_argument("--memory-spp", type=int, default=16)
    parser.add_argument("--memory-pass-spp", type=int, default=4)
    parser.add_argument("--memory-only", action="store_true", help="only the memory measurement")
    parser.add_argument("--memory-child", metavar="INTEGRATOR", help=argparse.SUPPRESS)
    parser.add_argument("--hard", nargs="*", metavar="LABEL",
                        help="also the hard skies (HARD; all, or those labelled, e.g. mars); implies --density")
    parser.add_argument("--density", action="store_true", help="also time fast-density (the σs·T distance proposal)")
    parser.add_argument("--strict", action="store_true", help="exit status 1 if a goal or the memory budget is missed")
    args = parser.parse_args(argv)
    args.density |= args.hard is not None

    if args.memory_child:
        memory_child(args.memory_child, args.memory_spp, args.memory_pass_spp)
        return 0
    if args.quick:
        args.width, args.height = 64, 32
    args.spp_fast = args.spp_fast or (32 if args.quick else 256)
    args.spp_stock = args.spp_stock or (32 if args.quick else 256)
    args.reference_spp = args.reference_spp or (1024 if args.quick else 4096)

    ok = True
    if not args.memory_only:
        print(f"skyref efficiency: {args.width}x{args.height} latlong earth-bruneton, observer 2 m, black ground, "
              f"max_depth {MAX_DEPTH}; fast {args.spp_fast} spp, volpathmis {args.spp_stock} spp, "
              f"reference: fast {args.reference_spp} spp" + (" [--quick]" if args.quick else ""))
        print("relMSE: mean ((x-ref)/ref)^2 - (stderr_ref/ref)^2 over significant pixels/channels; "
              "self: mean (stderr_x/ref)^2 (what relMSE should be if unbiased); eff = 1/(relMSE s)")
        header = (f"{'sky':<10} {'mode':<8} {'sun':>5} {'ref s':>7} {'mask':>5} | {'fast s':>7} {'fast S/s':>9} "
                  f"{'relMSE':>9} {'self':>9} | {'stock s':>7} {'stock S/s':>9} {'relMSE':>9} {'self':>9} | "
                  f"{'ratio':>7} {'goal':>5}  verdict" + ("   over fast-density" if args.density else ""))
        print(header)
        print("-" * len(header))
        hard = [sky for sky in HARD if args.hard is not None and (not args.hard or sky[0] in args.hard)]
        skies = [("clear", None, None, sun) for sun in args.suns] + hard
        for mode in args.modes:
            for label, preset, turbidity, sun in skies:
                r = configuration(mode, sun, args, preset, turbidity)
                f, s = r["fast"], r["stock"]
                goal = GOALS.get(sun) if label == "clear" else None
                verdict = "-" if goal is None else "met" if r["ratio"] >= goal else "NOT MET"
                ok &= goal is None or r["ratio"] >= goal
                print(f"{label:<10} {mode:<8} {sun:5g} {r['ref_seconds']:7.1f} {r['mask']:5.2f} | {f['seconds']:7.2f} "
                      f"{f['sps']:9.3g} {f['relmse']:9.3g} {f['self']:9.3g} | {s['seconds']:7.2f} {s['sps']:9.3g} "
                      f"{s['relmse']:9.3g} {s['self']:9.3g} | {r['ratio']:7.1f} "
                      f"{'' if goal is None else f'{goal:g}x':>5}  {verdict}"
                      + (f"   {r['over_density']:.2f}" if "over_density" in r else ""), flush=True)
    if args.memory or args.memory_only:
        ok &= memory(args)
    return 1 if args.strict and not ok else 0


if __name__ == "__main__":
    sys.exit(main())
