"""The HTML report: self-contained, escaped, and readable by a real browser (Chromium)."""

import base64
import hashlib
import io
import json
import math
import os
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from PIL import Image

from skyref.validate.registry import get_model, model_names
from skyref.atmosphere.presets import load_atmosphere
from skyref.scenes.aerial import ladder_panels, panel_index
from skyref.scenes.case import Case
from skyref.scenes.projection import pixel_directions
from skyref.validate import compare, plots
from skyref.validate.evaluate import case_result as scored_case
from skyref.validate.experiments.result import ExperimentResult, Figure, write_result
from skyref.validate.report import SCRIPTS, write_report
from skyref.validate.results import CaseResult, ModelResult

EVIL = "<script>alert(1)</script>"
CAMERA = {"projection": "latlong", "width": 32, "height": 16}
CHROMIUM = "chromium"
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--disable-extensions", "--hide-scrollbars"]


def sky(case: Case, directions: np.ndarray) -> np.ndarray:
    """A smooth, positive, made-up sky: Rayleigh-like lobe, an aureole, a dim ground."""
    cosine = np.clip(directions @ case.sun_direction, -1.0, 1.0)
    colour = np.array([0.3, 0.6, 1.0])
    aureole = 2.0 * np.exp(-(1.0 - cosine) * 20.0)
    value = (0.05 * (1.0 + cosine ** 2) + 0.02 * aureole)[..., None] * colour
    return np.where(directions[..., 2:3] < 0.0, 0.01, value)


def case_result(case_id: str, elevation_deg: float, models: dict, tmp: Path) -> CaseResult:
    case = Case(load_atmosphere("earth-bruneton"), sun_elevation=math.radians(elevation_deg),
                sun_azimuth=math.radians(30.0), camera=dict(CAMERA))
    directions, valid = pixel_directions(case.camera)
    radiance = sky(case, directions)
    reference = SimpleNamespace(path=tmp / f"{case_id}.exr", radiance=radiance, stderr=0.01 * radiance,
                                channels={}, metadata={"case": case.to_dict(), "render": {"spp": 64}})
    result = CaseResult(case_id, case, reference, directions, valid)
    for name, make in models.items():
        result.models[name] = make(radiance)
    return result


def covered(scale: float, significant: bool, masked_rows: int = 0):
    """A model's result: the reference × ``scale``, NaN on its last ``masked_rows`` rows (not covered there)."""
    def make(radiance):
        image = radiance * scale
        image[image.shape[0] - masked_rows:] = np.nan
        return ModelResult("", image, {"rrmse": abs(scale - 1), "mean_rel_err": scale - 1,
                                                  "p95_rel_err": abs(scale - 1), "delta_e2000_mean": 1.0,
                                                  "flip_mean": None, "noise_floor_rrmse": 0.01,
                                                  "significant_rrmse": significant,
                                                  "by_mask": {"sky": {"rrmse": abs(scale - 1)}},
                                                  "some_new_key": [1, 2]}, seconds=0.1)
    return make


#: A made-up validation.json (validate.checks.validation_json's layout): one check passes, one fails.
VALIDATION = {"variant": "quick", "passed": False, "seconds": 12.5, "versions": {"skyref": "0.1", "pvlib": "0.16.1"},
              "checks": [{"name": "clear-sky-spectrl2", "compares": f"a render vs {EVIL}", "figure_name": "max |x|",
                          "figure": 0.0123, "tolerance": 1.0, "passed": True, "seconds": 6.25,
                          "details": {"sun 30°": {"score": 0.0123}}},
                         {"name": "integrators-chi2", "compares": "fast vs volpathmis", "figure_name": "χ²/dof",
                          "figure": 2.5, "tolerance": 1.64, "passed": False, "seconds": 6.25, "details": {}}]}


#: Models scored for real on the made-up aerial references: two with aerial perspective, one without.
AERIAL_MODELS = ("fog-exp", "hoffman-preetham-2002", "preetham-1999")


def aerial_result(scene: str, tmp: Path) -> CaseResult:
    """An aerial Case of ``scene`` with a made-up decomposition (no render): the ladder's panels (or, for
    the terrain, everything below 1°) at their distances, grey surfaces, a reddening transmittance and
    a bluish in-scattering; scored by ``AERIAL_MODELS``."""
    camera = {"projection": "perspective", "width": 48, "height": 8, "fov_deg": 60.0, "azimuth_deg": 0.0,
              "elevation_deg": 0.8}
    case = Case(load_atmosphere("earth-bruneton"), math.radians(15.0), math.radians(180.0), camera=camera,
                scene=scene)
    directions, _ = pixel_directions(camera)
    down = directions[..., 2] < math.sin(math.radians(1.0 if scene == "terrain" else 0.0))
    depth = np.where(down, 2.0 / np.maximum(np.abs(directions[..., 2]), 2e-5), np.inf)
    if scene == "distance-ladder":
        panels = ladder_panels(case)
        index = panel_index(panels, directions)
        for i, panel in enumerate(panels):
            along = panel.slant_range ** 2 / (directions @ panel.centre)
            depth = np.where(index == i, along, depth)
    surfaces = np.isfinite(depth)[..., None]
    transmittance = np.where(surfaces, np.exp(-np.where(surfaces, depth[..., None], 0.0) * [0.5e-5, 1e-5, 2e-5]), 0.0)
    inscatter = np.where(surfaces, 0.02 * (1.0 - transmittance), 0.05) * [1.0, 1.5, 2.0]
    surface = np.where(surfaces, 0.1, 0.0) * np.ones(3)
    radiance = surface * transmittance + inscatter
    channels = {"depth.Z": depth, "stderr.depth.Z": np.where(surfaces[..., 0], 0.0, np.inf)}
    for name, image in (("surface", surface), ("transmittance", transmittance), ("inscatter", inscatter)):
        for k, c in enumerate("RGB"):
            channels[f"{name}.{c}"], channels[f"stderr.{name}.{c}"] = image[..., k], 0.01 * image[..., k]
    reference = SimpleNamespace(path=tmp / f"{scene}.exr", radiance=radiance, stderr=0.01 * radiance,
                                channels=channels, metadata={"case": case.to_dict(), "render": {"spp": 64}})
    return scored_case(f"aerial-{scene}", case, reference, [get_model(name) for name in AERIAL_MODELS])


#: The made-up models' objects, for the report's table of models: name, description, capabilities.
MADE_UP_MODELS = [SimpleNamespace(name="good", description="a good model", capabilities=frozenset({"sky"})),
                  SimpleNamespace(name=EVIL, description=f"described as {EVIL}", capabilities=frozenset({"sky"}))]

RENDER_SECONDS = 5.877978768999981
"""The first reference's render time, shown rounded."""


def made_up_results(tmp: Path) -> list[CaseResult]:
    """Two sky Cases (models "good" and EVIL; on the second "good" has no value on its last 4 rows and
    EVIL does not cover it) and the two aerial Cases, their references' paths in ``tmp``."""
    results = [
        case_result("sun-10 <b>", 10.0, {"good": covered(1.01, False), EVIL: covered(1.2, True)}, tmp),
        case_result("sun-40", 40.0, {"good": covered(0.98, True, masked_rows=4),
                                     EVIL: lambda r: ModelResult("", None, not_covered=f"no {EVIL} here")}, tmp),
        aerial_result("distance-ladder", tmp),
        aerial_result("terrain", tmp),
    ]
    results[0].reference.metadata["render"]["seconds"] = RENDER_SECONDS
    return results


def made_up_report(results: list[CaseResult], folder: Path) -> Path:
    """The report of ``results`` written into the new ``folder``, with every section and its models."""
    folder.mkdir()
    return write_report(folder, results, title=f"title {EVIL}", validation=VALIDATION,
                        models=MADE_UP_MODELS + [get_model(name) for name in AERIAL_MODELS])


@pytest.fixture(scope="module")
def report_results(tmp_path_factory) -> list[CaseResult]:
    return made_up_results(tmp_path_factory.mktemp("report-results"))


@pytest.fixture(scope="module")
def report(report_results, tmp_path_factory) -> Path:
    return made_up_report(report_results, tmp_path_factory.mktemp("report") / "out")


class Tags(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags: list[tuple[str, dict]] = []
        self.text: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))

    def handle_data(self, data):
        self.text.append(data)


def parsed(path: Path) -> Tags:
    parser = Tags()
    parser.feed(path.read_text(encoding="utf-8"))
    return parser


def test_every_image_is_an_embedded_png(report):
    images = [attrs for tag, attrs in parsed(report).tags if tag == "img"]
    # gallery, each Case: the reference and the colour bar, each covering model's thumbnail and heat map;
    # sky: 3 covering models, 2×(2 curves + maps), 1 trend plot; aerial: 2 covering models each, the
    # ladder's distance plot, the terrain's image rows: the reference's 3 images, 4 per model, a colour bar
    sky = 2 * 2 + 3 * 2 + 2 * 3 + 1
    aerial = 2 * (2 + 2 * 2) + 1 + (3 + 2 * 4 + 1)
    assert len(images) == sky + aerial
    for attrs in images:
        prefix = "data:image/png;base64,"
        assert attrs["src"].startswith(prefix)
        with Image.open(io.BytesIO(base64.b64decode(attrs["src"][len(prefix):], validate=True))) as image:
            assert image.format == "PNG"
            image.load()
            assert image.width > 0 and image.height > 0


def test_nothing_external_is_referenced(report):
    for tag, attrs in parsed(report).tags:
        for name in ("src", "href", "srcset", "poster", "data", "action", "background"):
            value = attrs.get(name)
            assert value is None or value.startswith(("data:", "#")), (tag, name, value)
    text = report.read_text(encoding="utf-8")
    assert "url(" not in text and "@import" not in text
    assert "<link" not in text


def test_user_strings_are_escaped(report):
    text = report.read_text(encoding="utf-8")
    assert "alert(1)</script>" not in text
    assert text.count("<script>") == len(SCRIPTS)      # the page's own: image check, sorting, comparison
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in text
    assert "sun-10 &lt;b&gt;" in text and "<b>" not in text
    parser = parsed(report)
    scripts = [attrs for tag, attrs in parser.tags if tag == "script"]
    assert scripts.count({"type": "application/json", "id": "cmp-data"}) == 1 and len(scripts) == len(SCRIPTS) + 1
    assert EVIL in "".join(parser.text)                 # shown to the reader as text
    assert "described as &lt;script&gt;" in text


def test_not_covered_reason_and_not_significant_mark(report):
    text = report.read_text(encoding="utf-8")
    assert "not covered: no &lt;script&gt;" in text
    assert 'class="ns"' in text and "≈" in text


def test_the_aerial_sections(report):
    text = report.read_text(encoding="utf-8")
    assert text.count('id="leaderboard"') == 1 and text.count('id="aerial-leaderboard"') == 1
    board = text[text.index('id="aerial-leaderboard"'):text.index("</section>", text.index('id="aerial-leaderboard"'))]
    assert "final_rrmse" in board and "transmittance_rrmse" in board and "Composite floor" in board
    assert "fog-exp" in board and "no aerial perspective" in board           # preetham-1999, with its reason
    alts = [attrs.get("alt", "") for tag, attrs in parsed(report).tags if tag == "img"]
    assert sum(alt.startswith("in-scattering and transmittance against distance") for alt in alts) == 1
    assert sum(alt.startswith("relative error of the transmittance of") for alt in alts) == 2   # terrain only
    assert text.count('class="scroll aerial-images"') == 1
    assert text.count('class="board sortable aerial-terms"') == 2
    assert "Composite floor of this Case" in text
    # each aerial Case's two tables say what they score: the whole image, then the surface pixels only
    assert text.count("<caption>Over the whole image: the final image on every pixel") == 2
    assert text.count("<caption>On the surface pixels only") == 2
    assert text.count("<caption>Over the sky pixels scored</caption>") == 2


def test_the_validation_section_lists_each_check(report):
    text = report.read_text(encoding="utf-8")
    section = text[text.index('<section id="validation">'):]
    section = section[:section.index("</section>")]
    assert "1/2 checks passed" in section and "(quick)" in section and "pvlib 0.16.1" in section
    rows = section.split("<tr>")[2:]
    assert len(rows) == 2
    assert "clear-sky-spectrl2" in rows[0] and "max |x| = 0.0123" in rows[0] and ">1<" in rows[0]
    assert 'class="pass">PASS' in rows[0] and ">6.2<" in rows[0] and "sun 30°" in rows[0]
    assert "integrators-chi2" in rows[1] and "χ²/dof = 2.5" in rows[1] and ">1.64<" in rows[1]
    assert 'class="fail">FAIL' in rows[1]
    assert "a render vs &lt;script&gt;" in section


def test_no_validation_no_section():
    from skyref.validate.validation_report import section

    assert section(None) == ""


def test_a_folder_gets_report_html_and_no_temporary_file_is_left(report):
    assert report.name == "report.html"
    assert [p.name for p in report.parent.iterdir()] == ["report.html"]
    assert report.stat().st_mode & 0o777 == 0o644


def test_no_paper_figure_section_without_black_ground_cases(report):
    assert 'id="paper-hillaire-2020"' not in report.read_text(encoding="utf-8")   # earth-bruneton, albedo 0.1


def test_every_registered_model_gets_a_solid_plot_style_of_its_own():
    styles = [plots.model_style(i) for i in range(len(model_names()) + 2)]   # and an engine, and one more
    assert len({(style["color"], style["marker"]) for style in styles}) == len(styles)
    assert {style["linestyle"] for style in styles} == {"-"}


def test_only_the_noise_floors_are_dashed_and_the_legend_says_so(report_results, monkeypatch):
    monkeypatch.setattr(plots, "figure_png", lambda figure: figure)
    figure = plots.error_vs_sun_elevation_plot(report_results[:2], "rrmse", "sky", ["good", EVIL])
    lines = figure.axes[0].get_lines()
    dashed = [line for line in lines if line.get_linestyle() == "--"]
    assert len(dashed) == 2 and all(np.allclose(line.get_ydata(), 0.01) for line in dashed)   # the floors
    assert {line.get_linestyle() for line in lines} == {"-", "--", "None"}                  # None: hollow
    legend = figure.legends[0]
    labels = [text.get_text() for text in legend.get_texts()]
    assert labels[:2] == ["good", "<script>alert(1)</script>"] and "noise floor (model's colour)" in labels
    assert legend.get_lines()[labels.index("noise floor (model's colour)")].get_linestyle() == "--"
    markers = {line.get_marker() for line in legend.get_lines()[:2]}
    assert len(markers) == 2                                                  # distinct markers too
    axes = plots.curve_plot(report_results[0], "almucantar", ["good"]).axes[0]
    assert axes.get_ylabel() == "radiance\n[sr⁻¹, per unit TOA irradiance]"


def test_the_colour_bar_text_is_readable_at_its_displayed_size():
    with Image.open(io.BytesIO(plots.heat_colour_bar())) as image:
        assert image.width == plots.BAR_WIDTH                                # shown at its own size
    assert plots.FONT_SIZE * plots.DPI / 72 >= 11                            # px


def test_models_are_described_and_numbers_rounded(report):
    text = report.read_text(encoding="utf-8")
    models = text[text.index('<section id="models">'):]
    models = models[:models.index("</section>")]
    assert models.count("<tr>") == 1 + 2 + len(AERIAL_MODELS)
    assert get_model("fog-exp").description.split(",")[0] in models and "a good model" in models
    assert '<td title="a good model">good</td>' in text                     # the leaderboard's tooltip
    assert f"seconds {RENDER_SECONDS:.3g}" in text and str(RENDER_SECONDS) not in text
    assert "spp 64" in text


def test_every_score_table_sorts_by_value(report):
    parser = parsed(report)
    boards = [attrs for tag, attrs in parser.tags if tag == "table" and "board" in attrs.get("class", "")]
    leaderboards = [attrs for attrs in boards if "validation" not in attrs["class"]][:2]
    assert all("sortable" in attrs["class"] for attrs in leaderboards)
    values = [attrs["data-value"] for tag, attrs in parser.tags if tag == "td" and "data-value" in attrs]
    assert "" in values                                                     # a model without a value
    assert all(value == "" or math.isfinite(float(value)) for value in values)


def test_every_inline_script_is_allowed_by_its_hash(report):
    text = report.read_text(encoding="utf-8")
    policy = next(attrs["content"] for tag, attrs in parsed(report).tags
                  if tag == "meta" and attrs.get("http-equiv") == "Content-Security-Policy")
    scripts = text.split("<script>")[1:]
    assert len(scripts) == len(SCRIPTS)
    for script in scripts:
        body = script[:script.index("</script>")]
        digest = base64.b64encode(hashlib.sha256(body.encode("utf-8")).digest()).decode("ascii")
        assert f"'sha256-{digest}'" in policy
    assert "unsafe-inline" not in policy and "default-src 'none'" in policy


def test_the_comparison_embeds_each_case_as_float16(report, report_results):
    text = report.read_text(encoding="utf-8")
    start = text.index('<script type="application/json" id="cmp-data">')
    block = text[text.index(">", start) + 1:text.index("</script>", start)]
    assert "<" not in block
    data = json.loads(block)
    assert [c["id"] for c in data] == [r.case_id for r in report_results]
    first, second = data[0], data[1]
    assert [name for name, _ in first["models"]] == ["good", EVIL] and [n for n, _ in second["models"]] == ["good"]
    reference = report_results[1].reference.radiance
    assert (second["height"], second["width"], second["step"]) == (*reference.shape[:2], 1)
    shown = compare.decoded(second["reference"], second["scale"], reference.shape)
    assert np.allclose(shown, reference, rtol=1e-3, atol=0)
    model = shown + compare.decoded(second["models"][0][1], second["scale"], reference.shape)   # the difference
    assert np.isnan(model[-4:]).all() and np.allclose(model[:-4], report_results[1].models["good"].image[:-4],
                                                      rtol=1e-3)
    assert second["unit"] == "sr⁻¹, per unit TOA irradiance" and second["channels"][1] == "550 nm"
    assert compare.stride(compare.MAX_WIDTH) == 1 and compare.stride(compare.MAX_WIDTH + 1) == 2


def test_curves_sample_the_pixels_on_the_almucantar(tmp_path):
    result = case_result("c", 30.0, {}, tmp_path)
    index, angle = plots.curve_samples(result, "almucantar")
    elevation = np.degrees(np.arcsin(result.directions.reshape(-1, 3)[index, 2]))
    assert np.all(np.abs(elevation - 30.0) <= 180.0 / CAMERA["height"])   # within a row of the sun's
    assert angle.min() < -150 and angle.max() > 150 and np.all(np.diff(angle) >= 0)
    index, angle = plots.curve_samples(result, "principal")
    d = result.directions.reshape(-1, 3)[index]
    across = np.abs(d[:, 0] * math.sin(math.radians(30)) - d[:, 1] * math.cos(math.radians(30)))
    assert np.all(across <= math.sin(math.pi / CAMERA["height"]))       # near the sun's vertical plane
    assert angle.min() < -150 and angle.max() > 150


def test_heat_map_signs(tmp_path):
    result = case_result("c", 30.0, {}, tmp_path)
    error = plots.relative_error(result, 1.25 * result.reference.radiance)
    assert np.allclose(error, 0.25)
    with Image.open(io.BytesIO(plots.heat_map(error))) as image:
        red, green, blue = np.asarray(image.convert("RGB"), dtype=float).mean(axis=(0, 1))
    assert red > blue + 50                                # too bright is red


def chromium() -> str:
    path = shutil.which(CHROMIUM) or shutil.which("/usr/bin/chromium")
    if path is None:
        pytest.fail("Debian's chromium is not installed (`apt-get install chromium`; make test installs it): "
                    "the report's browser check needs it")
    return path


def run_chromium(tmp: Path, *arguments: str) -> subprocess.CompletedProcess:
    profile = tmp / "profile"
    profile.mkdir(exist_ok=True)
    environment = dict(os.environ, HOME=str(tmp))
    return subprocess.run([chromium(), *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *arguments],
                          capture_output=True, text=True, timeout=120, env=environment, cwd=tmp)


def test_chromium_decodes_every_image(report, tmp_path):
    done = run_chromium(tmp_path, "--dump-dom", report.resolve().as_uri())
    assert done.returncode == 0, done.stderr[-2000:]
    assert 'data-images-bad="0"' in done.stdout, done.stdout[:500] + done.stderr[-2000:]
    assert 'data-images-ok="true"' in done.stdout
    assert 'id="validation"' in done.stdout and "integrators-chi2" in done.stdout


def test_chromium_screenshot_is_not_blank(report, tmp_path):
    shot = tmp_path / "shot.png"
    done = run_chromium(tmp_path, f"--screenshot={shot}", "--window-size=1400,2000", report.resolve().as_uri())
    assert done.returncode == 0 and shot.is_file(), done.stderr[-2000:]
    with Image.open(shot) as image:
        pixels = np.asarray(image.convert("RGB"), dtype=float)
    assert pixels.shape[:2] == (2000, 1400)
    assert pixels.std() > 20.0


def test_experiments_beside_the_report_are_shown_and_decode_in_chromium(tmp_path):
    """A report written into a folder with ``experiments/*.json`` (``skyref experiment``) embeds their
    figures, and the browser decodes them."""
    out = tmp_path / "out"
    out.mkdir()
    result = case_result("sun-10", 10.0, {"good": covered(1.01, False)}, tmp_path)
    png = plots.heat_colour_bar()
    write_result(out, ExperimentResult("ozone", f"Ozone {EVIL}", "quick", [f"finding {EVIL}"],
                                       {"columns": ["a"], "rows": [[1.5]]}, {}, [Figure("bar", EVIL, png)], 1.0))
    report = write_report(out, [result])
    text = report.read_text(encoding="utf-8")
    assert 'id="experiments"' in text and 'id="experiment-ozone"' in text and 'id="leaderboard"' in text
    assert "alert(1)</script>" not in text and "Ozone &lt;script&gt;" in text
    done = run_chromium(tmp_path, "--dump-dom", report.resolve().as_uri())
    assert done.returncode == 0, done.stderr[-2000:]
    assert 'data-images-bad="0"' in done.stdout and 'data-images-ok="true"' in done.stdout
    assert text[text.index('id="experiments"'):].count("data:image/png;base64,") == 1


def test_the_comparison_is_decimated_to_stay_within_its_byte_budget(report_results, monkeypatch):
    order = ["good", EVIL]
    data = json.loads(compare.data_json(report_results, order))
    assert compare.budget_step(report_results, order) == 1
    monkeypatch.setattr(compare, "MAX_BYTES", 2000)
    step = compare.budget_step(report_results, order)
    small = json.loads(compare.data_json(report_results, order))
    assert step > 1 and [c["step"] for c in small] == [step * c["step"] for c in data]
    assert sum(len(c["reference"]) + sum(len(m) for _, m in c["models"]) for c in small) <= 2000
