"""The ``skyref`` command line (docs/CONTRACT.md).

Exit codes (``skyref.errors.EXIT_CODES``): 0 success; 1 a failed check or a regression; 2 bad
input (``InputError``); 3 a model that raised or returned bad values (``ModelError``); 130 an
interruption (Ctrl-C), which says what finished work was kept and how to resume. Each error is
one line on stderr, without a traceback.
"""

import argparse
import os
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

from skyref.errors import EXIT_CODES, InputError, Interrupted, interruption
from skyref.scenes.case import AERIAL_SCENES, MODES
from skyref.scenes.render import DEFAULT_INTEGRATOR, DEFAULT_PASS_SPP

#: ``--integrator``'s choices in the order of its help: ``scenes.sky.INTEGRATORS``, which imports Mitsuba (slow to
#: load for ``--help``); ``tests/test_cli.py`` checks that the two hold the same names.
CLI_INTEGRATORS = ("fast", "fast-density", "volpathmis", "volpath")


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line and exit code 2."""

    def error(self, message: str):
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        sys.exit(2)


def _presets(args: argparse.Namespace) -> int:
    from skyref.atmosphere.presets import atmosphere_to_toml, load_atmosphere, preset_names
    from skyref.atmosphere.summary import atmosphere_table

    if args.toml:
        print(atmosphere_to_toml(load_atmosphere(args.toml)), end="")
        return 0
    print("\n\n".join(atmosphere_table(load_atmosphere(name)) for name in preset_names()))
    return 0


def _models(args: argparse.Namespace) -> int:
    import textwrap

    from skyref.validate.registry import get_model, model_names

    for name in model_names():
        model = get_model(name)
        print(f"{name}  [{', '.join(sorted(model.capabilities))}]")
        print(textwrap.indent(textwrap.fill(model.description, 88), "    "))
    return 0


def _check_model(args: argparse.Namespace) -> int:
    """Run the model contract (``validate.contract``) on the model ``args.spec`` names.

    One PASS/FAIL line per check, exit 1 if any fails.
    """
    from skyref.validate.registry import get_model
    from skyref.validate.contract import check_contract

    model = get_model(args.spec)
    checks = check_contract(model)
    for check in checks:
        print(check.line())
    failed = sum(not check.passed for check in checks)
    print(f"{model.name}: {len(checks) - failed}/{len(checks)} checks passed")
    return 1 if failed else 0


def _named_models(names: list[str] | None, builtin: bool = True) -> list:
    """The models ``--model`` names, or (unless ``builtin`` is False: ``--no-builtin``) every built-in model.

    Each is checked (``base.check_model``), each once and no two of one name (InputError
    otherwise), before any work.
    """
    from skyref.validate.registry import BUILT_IN, get_model, unique_models

    return unique_models([get_model(name) for name in names or (BUILT_IN if builtin else [])])


def _image_models(names: list[str] | None, builtin: bool = True) -> list:
    """The named models, or every built-in model, that draw skies or aerial perspective.

    They are scored on the image Cases: a model without what a Case needs is "not covered" there,
    with the reason.
    """
    from skyref.atmosphere.models.base import AERIAL, SKY

    return [m for m in _named_models(names, builtin) if m.capabilities & {SKY, AERIAL}]


def _sun_models(names: list[str] | None, builtin: bool = True) -> list:
    """The named models, or every built-in model, that give the sun's transmittance (the sunlight Cases)."""
    from skyref.atmosphere.models.base import SUN

    return [m for m in _named_models(names, builtin) if SUN in m.capabilities]


def _baseline(path: str | None) -> dict | None:
    """The ``--baseline`` scores JSON, read and checked before any work, or None when none is given.

    InputError if it is missing or not a scores JSON.
    """
    if path is None:
        return None
    from skyref.validate.regression import load_scores

    return load_scores(path, "--baseline")


def _comparable(baseline: dict | None, path: str | None, polarized: bool) -> None:
    """Check, before any work, that the ``--baseline`` scores the intensity this run scores (InputError if not).

    ``validate.regression.check_comparable``: a scalar and a polarised run differ by polarisation, not by
    the models.
    """
    if baseline is None:
        return
    from skyref.validate.regression import check_comparable

    check_comparable(baseline, polarized, "--baseline", path)


def _verdict(scores: dict, baseline: dict | None, path: str | None) -> int:
    """Exit code of a regression check against the ``baseline`` scores read from ``path`` (0 when none is given)."""
    if baseline is None:
        return 0
    from skyref.validate.regression import regressions

    found = regressions(scores, baseline)
    for regression in found:
        print(f"REGRESSION {regression}")
    print(f"{len(found)} regression(s) against {path}")
    return 1 if found else 0


@contextmanager
def _cluster(address: str | None) -> Iterator:
    """A ``dask.distributed`` Client of the ``--scheduler`` at ``address``, connected before any work, or None.

    InputError within ``scenes.job.SCHEDULER_TIMEOUT`` seconds when none answers.
    """
    if address is None:
        yield None
        return
    from skyref.scenes.job import cluster_client

    with cluster_client(address, "--scheduler") as client:
        yield client


def _score(args: argparse.Namespace) -> int:
    from skyref.scenes.case import Case
    from skyref.scenes.reference import read_reference
    from skyref.validate.evaluate import case_result
    from skyref.validate.leaderboard import format_leaderboards
    from skyref.validate.report import write_report
    from skyref.files import output_file, write_json

    models = _image_models(args.model)
    if not models:
        raise InputError("--model", ", ".join(args.model), "gives the sun's transmittance only: `skyref score` "
                                                         "scores images (`skyref suite` scores sun models)")
    baseline = _baseline(args.baseline)
    if args.json:
        output_file("--json", args.json)
    report = _output_folder(args.report, "--report") if args.report else None
    reference = read_reference(args.reference)
    case = Case.from_dict(reference.case)
    _comparable(baseline, args.baseline, case.polarized)
    result = case_result(Path(args.reference).stem, case, reference, models)
    scores = {**result.to_json(), "reference": str(args.reference), "case": reference.case,
              "polarized": case.polarized}
    print(format_leaderboards([result]))
    if args.json:
        write_json(Path(args.json), scores)
    if report:
        print(f"report: {write_report(report / 'report.html', [result], models=models)}")
    return _verdict(scores, baseline, args.baseline)


def _validation_document(path: str | None, out: str) -> dict | None:
    """The ``validation.json`` for the report, read before anything runs (InputError if unreadable).

    ``--validation FILE`` if given, else ``OUT/validation.json`` if there is one, else None.
    """
    from skyref.validate.checks import read_validation

    if path is None and not (Path(out) / "validation.json").is_file():
        return None
    return read_validation(path or Path(out) / "validation.json")


def _run_suite(cases: list, out: str, models: list, images: str | None, quiet: bool, scheduler: str | None = None,
               sun_models: list | None = None, validation: str | None = None, all_threads: bool = False,
               engine_name: str | None = None) -> dict:
    import time

    from skyref.validate.leaderboard import format_leaderboards
    from skyref.validate.suite import plan_line, run_suite, suite_scores

    document = _validation_document(validation, out)
    done = [0, time.perf_counter()]  # Cases done, when the last one finished
    bars = _PassBars(quiet)

    def progress(case_id: str, what: str) -> None:
        bars.close()
        now = time.perf_counter()
        done[0] += 1
        if not quiet:
            print(f"[{done[0]}/{len(cases)}] {case_id}: reference {what}, scored ({now - done[1]:.1f} s)", flush=True)
        done[1] = now

    if images:
        from skyref.validate.suite import check_engine_folder, checked_engine_name

        engine_name = checked_engine_name(Path(images), engine_name, models + (sun_models or []))
        check_engine_folder(images, [c.case_id for c in cases])
    if not quiet:
        print(plan_line(cases, out), flush=True)
    done[1] = time.perf_counter()
    with _cluster(scheduler) as client, _resumable(lambda: _kept_references(Path(out) / "references"), RESUME_SUITE):
        try:
            results = run_suite(cases, out, models, Path(images) if images else None, progress, client, sun_models,
                                document, deterministic=not all_threads,
                                pass_progress=bars.update if bars.on else None, engine_name=engine_name)
        finally:
            bars.close()
    print(format_leaderboards(results))
    print(f"report: {Path(out) / 'report.html'}")
    return suite_scores(results)


class _PassBars:
    """A tqdm bar on stderr of the passes of the reference being rendered (with its ETA).

    Off when quiet or when stderr is not a terminal (CI logs keep only the per-Case lines).
    """

    def __init__(self, quiet: bool):
        self.on = not quiet and sys.stderr.isatty()
        self.bar = None

    def update(self, case_id: str, done: int, total: int) -> None:
        if self.bar is None:
            from tqdm import tqdm

            # from the first finished pass on (its rate and ETA from the next); each pass shown
            self.bar = tqdm(total=total, initial=done, desc=f"  {case_id} passes", unit="pass", file=sys.stderr,
                            leave=False, mininterval=0, miniters=1)
        else:
            self.bar.update(done - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


@contextmanager
def _resumable(kept: Callable[[], str], resume: str) -> Iterator[None]:
    """Turn an interruption (Ctrl-C: ``skyref.errors.interruption``) of the block into ``Interrupted(kept(), resume)``.

    That says what finished work was kept and how to go on from it.
    """
    try:
        yield
    except BaseException as error:
        if interruption(error):
            raise Interrupted(kept(), resume) from None
        raise


def _kept_passes(job_dir: Path) -> str:
    """What an interrupted render kept: the finished passes in its job folder (``scenes.job``)."""
    from skyref.scenes.job import finished_passes

    passes = finished_passes(job_dir)
    if not passes:
        return f"no finished pass was kept (job folder {job_dir})"
    span = f"pass {passes[0]}" if len(passes) == 1 else f"passes {passes[0]} to {passes[-1]}"
    return f"{len(passes)} finished pass{'es' * (len(passes) != 1)} ({span}) kept in {job_dir}"


def _kept_references(folder: Path) -> str:
    """What an interrupted suite or experiment kept.

    The finished references in its cache folder and the finished passes of the one in progress
    (``validate.cache.kept_passes``).
    """
    from skyref.validate.cache import kept_passes

    count = len(list(folder.glob("*.exr"))) if folder.is_dir() else 0
    passes = kept_passes(folder)
    return f"{count} finished reference{'s' * (count != 1)} kept in {folder}" + (f", and {passes}" if passes else "")


#: How to go on after an interrupted suite or experiment.
RESUME_SUITE = "rerun the same command to resume: the kept references and passes are reused"


def _suite(args: argparse.Namespace) -> int:
    from skyref.scenes.gbuffer import GBUFFER_SUFFIX
    from skyref.scenes.suite import polarized_suite, quick_suite, standard_suite
    from skyref.validate.suite import export_cases

    cases = quick_suite() if args.quick else standard_suite()
    if args.polarized:
        cases = polarized_suite(cases)
    if args.export_cases:
        paths = export_cases(cases, args.export_cases)
        print(f"{len(paths)} Cases written to {args.export_cases} (<case id>.json and <case id>{GBUFFER_SUFFIX})")
        return 0
    if not args.out:
        raise InputError("--out", None, "needed to run the suite (or use --export-cases DIR)")
    if args.engine_name is not None and not args.model_images:
        raise InputError("--engine-name", args.engine_name, "names the --model-images engine: give --model-images DIR")
    builtin = not args.no_builtin
    if not builtin and not args.model and not args.model_images:
        raise InputError("--no-builtin", None, "leaves nothing to score: give --model-images DIR or --model NAME")
    baseline = _baseline(args.baseline)
    _comparable(baseline, args.baseline, args.polarized)
    scores = _run_suite(cases, args.out, _image_models(args.model, builtin), args.model_images, args.quiet,
                        args.scheduler, _sun_models(args.model, builtin), args.validation, args.all_threads,
                        args.engine_name)
    return _verdict(scores, baseline, args.baseline)


def _demo(args: argparse.Namespace) -> int:
    from skyref.scenes.suite import quick_suite

    print("skyref demo: the quick suite (references rendered once, then cached in "
          f"{args.out}/references)")
    _run_suite(quick_suite(), args.out, _image_models(None), None, args.quiet, sun_models=_sun_models(None),
               validation=args.validation, all_threads=args.all_threads)
    return 0


def _output_folder(value: str, option: str = "--output"):
    """The ``option`` folder ``value`` as a Path, created if missing (InputError if it is a file)."""
    output = Path(value)
    if output.exists() and not output.is_dir():
        raise InputError(option, value, "is not a folder")
    output.mkdir(parents=True, exist_ok=True)
    return output


def _validate(args: argparse.Namespace) -> int:
    """Run the self-validation checks: one line each, ``validation.json``, exit 1 if any fails."""
    from skyref.files import output_file
    from skyref.validate.checks import run_checks, write_validation

    if args.json:
        path = output_file("--json", args.json)
    else:
        path = _output_folder(args.output) / "validation.json"
    variant = "quick" if args.quick else "full"
    print(f"skyref validate ({variant})", flush=True)
    results = run_checks(variant, lambda result: print(result.line(), flush=True))
    write_validation(path, variant, results)
    failed = [r.name for r in results if not r.passed]
    print(f"{len(results) - len(failed)}/{len(results)} checks passed"
          + (f" (failed: {', '.join(failed)})" if failed else "") + f"; {path}")
    return 1 if failed else 0


def _experiment(args: argparse.Namespace) -> int:
    """Run one research experiment into ``--output``; write ``experiments.html`` of every experiment there."""
    from skyref.validate.experiments import run_experiment
    from skyref.validate.report import write_report

    output = _output_folder(args.output)
    print(f"skyref experiment {args.name} ({'quick' if args.quick else 'full'})", flush=True)
    with _resumable(lambda: _kept_references(output / "references"), RESUME_SUITE):
        result, path = run_experiment(args.name, output, args.quick, lambda line: print(line, flush=True),
                                      deterministic=not args.all_threads)
    for finding in result.findings:
        print(f"- {finding}")
    report = write_report(output / "experiments.html", [], title="skyref research experiments")
    print(f"{result.seconds:.0f} s; {path}; report: {report}")
    return 0


def _render(args: argparse.Namespace) -> int:
    import math
    from skyref.atmosphere.presets import load_atmosphere
    from skyref.errors import in_range, non_negative
    from skyref.files import output_file
    from skyref.scenes.case import Case
    from skyref.scenes.preview import polarisation_path, preview_path, write_polarisation_preview, write_preview
    from skyref.scenes.job import render_job
    from skyref.scenes.projection import check_camera
    from skyref.scenes.render import check_pass_size, check_seed, pass_plan, pass_size, write_rendered

    check_seed(args.seed, "--seed")
    output = output_file("--output", args.output, ".exr")
    output_file("--output", preview_path(output))  # the PNG preview beside it
    if args.polarized:
        output_file("--output", polarisation_path(output))
    job_dir = Path(args.job) if args.job else output.with_name(output.name + ".job")
    if job_dir.exists() and not job_dir.is_dir():
        raise InputError("--job", str(job_dir), "is a file, not a job folder")
    atmosphere = load_atmosphere(args.atmosphere, args.turbidity)
    if args.albedo is not None:
        atmosphere = atmosphere.with_albedo(in_range("--albedo", args.albedo, 0.0, 1.0))
    from skyref.scenes.aerial import DEFAULT_VIEWS
    from skyref.scenes.projection import PERSPECTIVE_DEFAULTS

    scene = DEFAULT_VIEWS.get(args.scene)
    width = scene.width if args.width is None else args.width
    altitude = non_negative("--altitude", scene.altitude if args.altitude is None else args.altitude)
    projection = args.projection or ("perspective" if args.scene else "latlong")
    height = args.height if args.height is not None else \
        (max(width // 2, 1) if projection in ("latlong", "perspective") else width)
    camera = check_camera({"projection": projection, "width": width, "height": height}, CAMERA_OPTIONS)
    if projection == "perspective":
        given = {"fov_deg": args.fov, "azimuth_deg": args.view_azimuth, "elevation_deg": args.view_elevation}
        angles = scene.camera(atmosphere.ground_radius, altitude, camera["height"] / width) if scene else \
            PERSPECTIVE_DEFAULTS
        camera = check_camera({**camera, **{key: angles[key] if value is None else value
                                            for key, value in given.items()}}, CAMERA_OPTIONS)
    case = Case(atmosphere, math.radians(in_range("--sun-elevation", args.sun_elevation, -90.0, 90.0)),
                math.radians(args.sun_azimuth), altitude, camera, args.mode, args.scene, args.polarized)
    if args.spp is not None and args.target_error is not None:
        raise InputError("--target-error", args.target_error, "give --spp or --target-error, not both")
    spp = (scene.spp if scene else DEFAULT_SKY_SPP) if args.spp is None and args.target_error is None else args.spp
    check_pass_size(case.camera, pass_size(args.pass_spp) if spp is None else max(pass_plan(spp, args.pass_spp)))
    with _cluster(args.scheduler) as client, \
            _resumable(lambda: _kept_passes(job_dir), "rerun the same command to resume from them"):
        rendered = render_job(case, job_dir, args.integrator, args.max_depth, args.seed, spp=spp,
                              target_error=args.target_error, pass_spp=args.pass_spp, scheduler=client,
                              device=args.device, aovs=args.aovs or args.scene is not None,
                              deterministic=not args.all_threads, progress=_job_progress(args.quiet))
    write_rendered(output, case, rendered)
    write_preview(preview_path(output), rendered.radiance)
    if case.polarized:
        write_polarisation_preview(polarisation_path(output), rendered.radiance, rendered.aovs["S1"][0],
                                   rendered.aovs["S2"][0])
    if not args.quiet:
        if sys.stderr.isatty():
            print(file=sys.stderr)
        print(f"{output} ({rendered.record['seconds']:.1f} s), preview {preview_path(output)}")
        if scene:
            _print_convergence(rendered)
    return 0


#: Samples per pixel of a sky render unless --spp or --target-error is given (an aerial one takes
#: its scene's, ``scenes.aerial.DEFAULT_VIEWS``).
DEFAULT_SKY_SPP = 256
#: The command-line option of each camera key, for the messages of ``check_camera``.
CAMERA_OPTIONS = {"width": "--width", "height": "--height", "projection": "--projection", "fov_deg": "--fov",
                  "azimuth_deg": "--view-azimuth", "elevation_deg": "--view-elevation"}


def _print_convergence(rendered) -> None:
    """The aerial reference's median relative standard errors and whether they are converged."""
    from skyref.scenes.aerial import CONVERGED, is_converged, median_relative_errors

    medians = median_relative_errors(rendered.radiance, rendered.stderr, rendered.aovs)
    groups = ", ".join(f"{name} {'/'.join(f'{100 * e:.2g}' for e in values)}" for name, values in medians.items())
    verdict = "converged" if is_converged(medians) else \
        "not converged (limits: " + ", ".join(f"{name} {100 * limit:g}" for name, limit in CONVERGED.items()) + ")"
    print(f"median relative stderr (R/G/B, %): {groups}: {verdict}")


def _job_progress(quiet: bool):
    """A progress callback for ``render_job``, or None when quiet.

    After each pass, its line (passes, error estimate, ETA) on stderr: rewritten in place on a
    terminal, one line per pass when piped.
    """
    if quiet:
        return None
    terminal = sys.stderr.isatty()

    def progress(state) -> None:
        print(("\r" if terminal else "") + state.line(), end="" if terminal else "\n", file=sys.stderr,
              flush=True)
    return progress


def _add_render_options(command: argparse.ArgumentParser) -> None:
    command.add_argument("--atmosphere", required=True, metavar="PRESET|FILE.toml")
    command.add_argument("--turbidity", type=float, help="turbidity T of a turbidity-driven aerosol (earth-preetham)")
    command.add_argument("--sun-elevation", type=float, required=True, metavar="DEG")
    command.add_argument("--sun-azimuth", type=float, default=0.0, metavar="DEG",
                         help="from +X toward +Y (default 0)")
    command.add_argument("--altitude", type=float, default=2.0, metavar="M",
                         help="observer altitude (default 2 m; aerial: the scene's)")
    command.add_argument("--albedo", type=float, help="ground albedo (default: the atmosphere's)")
    command.add_argument("--projection", choices=("latlong", "fisheye", "perspective"),
                         help="default latlong (sky), perspective (aerial)")
    command.add_argument("--fov", type=float, metavar="DEG",
                         help="perspective: horizontal field of view (default 60; aerial: the scene's)")
    command.add_argument("--view-azimuth", type=float, metavar="DEG",
                         help="perspective: view azimuth (default 0; aerial: the scene's)")
    command.add_argument("--view-elevation", type=float, metavar="DEG",
                         help="perspective: view elevation (default 5; aerial: the scene's)")
    command.add_argument("--width", type=int, default=256, help="default 256 (aerial: the scene's)")
    command.add_argument("--height", type=int, help="default: width/2 for latlong and perspective, width for fisheye")
    command.add_argument("--spp", type=int,
                         help="samples per pixel (default 256, aerial: the scene's; unless --target-error)")
    command.add_argument("--target-error", type=float, metavar="REL",
                         help="render passes until the 95th-percentile relative standard error is <= REL")
    command.add_argument("--pass-spp", type=int, default=DEFAULT_PASS_SPP,
                         help=f"samples per pass (default {DEFAULT_PASS_SPP})")
    command.add_argument("--scheduler", metavar="ADDRESS", help="a dask.distributed scheduler (default: render here)")
    command.add_argument("--job", metavar="DIR",
                         help="job folder of finished passes: rerun to resume (default: OUTPUT.job)")
    command.add_argument("--mode", choices=MODES, default="rgb")
    command.add_argument("--integrator", choices=CLI_INTEGRATORS, default=DEFAULT_INTEGRATOR,
                         help="skyref's fast integrator (default), the same with its σs·T distance proposal "
                              "(fast-density), or Mitsuba's stock volpathmis or volpath (cross-checks)")
    command.add_argument("--polarized", action="store_true",
                         help="solve for polarised light: R, G, B its intensity, S1/S2/S3 (Q, U, V) channels with "
                              "their stderr, referred to each pixel's meridian (docs/CONTRACT.md); the fast "
                              "integrator, or volpath with --mode spectral")
    command.add_argument("--aovs", action="store_true",
                         help="with --integrator fast: also write order1/2/3, transmittance, surface, inscatter "
                              "and depth channels")
    command.add_argument("--device", choices=("llvm", "cuda"), default="llvm",
                         help="Mitsuba's CPU llvm variants (default) or its CUDA variants on an NVIDIA GPU")
    _all_threads_argument(command)
    command.add_argument("--max-depth", type=int, default=-1, help="-1: unbounded; 2: single scattering")
    command.add_argument("--seed", type=int, default=0,
                         help="base seed, 0 to 65535 (default 0): pass i is rendered with seed * 65536 + i")
    command.add_argument("--output", required=True, metavar="FILE.exr")
    command.add_argument("--quiet", action="store_true", help="no progress bar or summary line")


def _all_threads_argument(command: argparse.ArgumentParser) -> None:
    command.add_argument("--all-threads", action="store_true",
                         help="render each pass on every Dr.Jit thread (faster on many cores; the sums then "
                              "differ between runs in the last bits; default: one thread, bitwise reproducible)")


def parser() -> argparse.ArgumentParser:
    """The ``skyref`` argument parser, its commands and options (docs/CONTRACT.md, "Command line").

    Returns
    -------
    argparse.ArgumentParser
        The parser; each command sets ``run``, the function that runs it.
    """
    top = _Parser(prog="skyref", description="Reference skies and scores for sky models.")
    commands = top.add_subparsers(dest="command", required=True, parser_class=_Parser)

    presets = commands.add_parser("presets", help="list atmosphere presets with their key coefficients")
    presets.add_argument("--toml", metavar="PRESET|FILE.toml",
                         help="print this atmosphere as TOML (a starting point for your own file)")
    presets.set_defaults(run=_presets)

    models = commands.add_parser("models", help="list the sky models with their capabilities")
    models.set_defaults(run=_models)

    check_model = commands.add_parser("check-model", help="check a model against the model contract (shapes, "
                                      "NaN pixels, no air, NotCovered, spectral vs rgb)")
    check_model.add_argument("spec", metavar="SPEC", help="a model's name, package.module:attribute or "
                             "path/to/file.py:attribute (as --model takes it)")
    check_model.set_defaults(run=_check_model)

    render = commands.add_parser("render", help="render a reference image")
    kinds = render.add_subparsers(dest="kind", required=True, parser_class=_Parser)
    sky = kinds.add_parser("sky", help="a reference sky (latlong or fisheye) as EXR + PNG preview")
    _add_render_options(sky)
    sky.set_defaults(run=_render, scene=None)
    aerial = kinds.add_parser("aerial", help="an aerial reference: a scene seen through the atmosphere, with "
                                             "depth, transmittance, surface and inscatter channels")
    aerial.add_argument("--scene", required=True, choices=AERIAL_SCENES)
    _add_render_options(aerial)
    aerial.set_defaults(run=_render, altitude=None, width=None)

    score = commands.add_parser("score", help="score models against one reference EXR")
    score.add_argument("--reference", required=True, metavar="FILE.exr")
    score.add_argument("--model", action="append", metavar="NAME",
                       help="a model name, package.module:attribute or path/to/file.py:attribute (repeatable; "
                            "default: every built-in model that draws images)")
    score.add_argument("--json", metavar="OUT.json", help="write the scores JSON")
    score.add_argument("--report", metavar="DIR", help="write DIR/report.html")
    score.add_argument("--baseline", metavar="OLD.json", help="exit 1 if any metric got worse than in OLD.json")
    score.set_defaults(run=_score)

    suite = commands.add_parser("suite", help="render (or reuse) the standard suite and score every model")
    suite.add_argument("--quick", action="store_true", help="the quick subset (minutes)")
    suite.add_argument("--out", metavar="DIR", help="references cache, scores.json and report.html")
    suite.add_argument("--model", action="append", metavar="NAME",
                       help="a model to score: a name, package.module:attribute or path/to/file.py:attribute "
                            "(repeatable; default: every built-in model, the sun models on the sunlight Cases)")
    suite.add_argument("--model-images", metavar="DIR",
                       help="also score an engine's images DIR/<case id>.exr (R, G, B) as a model")
    suite.add_argument("--engine-name", metavar="NAME",
                       help="the --model-images engine's name in the scores and report (default: DIR's name)")
    suite.add_argument("--no-builtin", action="store_true",
                       help="score no built-in model unless --model names it (e.g. the engine alone)")
    suite.add_argument("--polarized", action="store_true",
                       help="polarised references (the fast integrator's vector radiative transfer): models are "
                            "scored against their intensity I (default: the scalar intensity of the literature)")
    suite.add_argument("--export-cases", metavar="DIR", help="write the Cases as DIR/<case id>.json and stop")
    suite.add_argument("--baseline", metavar="OLD.json", help="exit 1 if any metric got worse than in OLD.json")
    suite.add_argument("--scheduler", metavar="ADDRESS",
                       help="render missing references on this dask.distributed scheduler's cluster")
    suite.add_argument("--validation", metavar="FILE", help="a validation.json of `skyref validate` for the "
                       "report (default: OUT/validation.json if there is one)")
    _all_threads_argument(suite)
    suite.add_argument("--quiet", action="store_true",
                       help="no plan line, per-Case lines or pass bar (the leaderboard is still printed)")
    suite.set_defaults(run=_suite)

    validate = commands.add_parser("validate", help="check the reference against independent solvers and "
                                                    "published values (validation.json; exit 1 if a check fails)")
    variant = validate.add_mutually_exclusive_group()
    variant.add_argument("--quick", action="store_true", help="the CI subset (well under a minute)")
    variant.add_argument("--full", action="store_true", help="every check in full (the default; under 2 minutes)")
    validate.add_argument("--output", default="skyref-validation", metavar="DIR",
                          help="folder for validation.json (default skyref-validation)")
    validate.add_argument("--json", metavar="OUT.json", help="write the results here instead of DIR/validation.json")
    validate.set_defaults(run=_validate)

    from skyref.validate.experiments import EXPERIMENTS

    experiment = commands.add_parser("experiment", help="run a research experiment: figures and numbers in "
                                                        "DIR/experiments/, shown in DIR/experiments.html")
    experiment.add_argument("name", choices=list(EXPERIMENTS), metavar="NAME",
                            help=f"one of {', '.join(EXPERIMENTS)}")
    experiment.add_argument("--output", default="skyref-experiments", metavar="DIR",
                            help="output folder (default skyref-experiments; references cached in DIR/references)")
    experiment.add_argument("--quick", action="store_true", help="tiny resolution, about a minute")
    _all_threads_argument(experiment)
    experiment.set_defaults(run=_experiment)

    demo = commands.add_parser("demo", help="what `make demo` runs: the quick suite, leaderboard and report")
    demo.add_argument("--out", default="skyref-demo", metavar="DIR", help="output folder (default skyref-demo)")
    demo.add_argument("--validation", metavar="FILE", help="a validation.json of `skyref validate` for the "
                      "report (default: OUT/validation.json if there is one)")
    _all_threads_argument(demo)
    demo.add_argument("--quiet", action="store_true",
                      help="no plan line, per-Case lines or pass bar (the leaderboard is still printed)")
    demo.set_defaults(run=_demo)
    return top


def main(argv: Sequence[str] | None = None) -> int:
    """Run one ``skyref`` command; errors become one line on stderr and an exit code.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit code (``skyref.errors.EXIT_CODES``; 1 also when Dr.Jit's LLVM backend is missing or too old).
    """
    from skyref.plugins.llvm import LLVMError

    args = parser().parse_args(argv)
    try:
        try:
            return args.run(args)
        except BaseException as error:  # an interruption outside a resumable block kept nothing
            if interruption(error) and not isinstance(error, Interrupted):
                raise Interrupted("nothing was kept", "rerun the command") from None
            raise
    except tuple(EXIT_CODES) as error:
        interrupted = isinstance(error, Interrupted)
        if interrupted and sys.stderr.isatty():
            print(file=sys.stderr)  # below a progress line rewritten in place
        print(f"skyref: {'' if interrupted else 'error: '}{error}", file=sys.stderr)
        return next(code for kind, code in EXIT_CODES.items() if isinstance(error, kind))
    except LLVMError as error:
        print(f"skyref: error: {error}", file=sys.stderr)
        return 1


def console() -> None:
    """Entry point of the ``skyref`` console script: exits with ``main``'s code.

    A reader that stops early (``| head``) ends the output quietly, without a traceback.
    """
    try:
        sys.exit(main())
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at exit
        sys.exit(1)
