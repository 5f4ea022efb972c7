"""The report driven in Debian's chromium (Playwright with the system browser, no download): sorting,
the gallery's layout at 1400 px, and the interactive comparison."""

import math
import shutil

import numpy as np
import pytest
from playwright.sync_api import sync_playwright

from skyref.scenes.preview import tone_mapped
from skyref.validate import plots
from tests.validate.test_report import EVIL, made_up_report, made_up_results

WIDTH = 1400
"""px: the viewport's width."""


@pytest.fixture(scope="module")
def report_results(tmp_path_factory):
    return made_up_results(tmp_path_factory.mktemp("report-results"))


@pytest.fixture(scope="module")
def page(report_results, tmp_path_factory):
    """The report open in chromium at a 1400 × 900 viewport; the console's errors in ``page.errors``."""
    chromium = shutil.which("chromium")
    if chromium is None:
        pytest.fail("Debian's chromium is not installed (`apt-get install chromium`)")
    with sync_playwright() as driver:
        browser = driver.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": WIDTH, "height": 900})
        page.errors = []
        page.on("console", lambda message: page.errors.append(message.text) if message.type == "error" else None)
        page.on("pageerror", lambda error: page.errors.append(str(error)))
        page.goto(made_up_report(report_results, tmp_path_factory.mktemp("report") / "out").resolve().as_uri())
        page.wait_for_selector("body[data-images-ok]")
        yield page
        browser.close()


def column(page, table: str, index: int) -> list[str]:
    """The texts of one column of the table ``table`` (a CSS selector), top to bottom."""
    return page.eval_on_selector_all(f"{table} tbody tr", f"rows => rows.map(r => r.cells[{index}].innerText)")


def test_the_page_loads_without_errors(page):
    assert page.get_attribute("body", "data-images-ok") == "true"
    assert page.errors == []                      # a script blocked by the policy would be reported here


def test_a_leaderboard_sorts_by_a_clicked_column(page):
    board = "#aerial-leaderboard table.board"
    names = column(page, board, 1)
    assert names == ["fog-exp", "hoffman-preetham-2002", "preetham-1999"]   # by final_rrmse
    header = page.locator(f"{board} thead th", has_text="final_mean_rel_err")
    header.click()                                                           # ascending: hoffman's is lower
    assert column(page, board, 1) == ["hoffman-preetham-2002", "fog-exp", "preetham-1999"]
    assert header.get_attribute("aria-sort") == "ascending"
    header.click()                                                           # descending; no value stays last
    assert column(page, board, 1) == ["fog-exp", "hoffman-preetham-2002", "preetham-1999"]
    by_name = page.locator(f"{board} thead th", has_text="model")
    by_name.click()
    by_name.click()                                                          # by the names' text, descending
    assert column(page, board, 1) == sorted(names, reverse=True)


def test_the_gallery_fits_1400_px_with_every_reference_visible(page):
    assert page.evaluate("document.documentElement.scrollWidth") <= WIDTH
    gallery = page.locator("#gallery")
    assert gallery.evaluate("g => g.scrollWidth <= g.clientWidth")
    references = page.locator("#gallery figure.ref img.thumb")
    assert references.count() == 4
    for i in range(references.count()):
        box = references.nth(i).bounding_box()
        assert box["x"] >= 0 and box["x"] + box["width"] <= WIDTH
    for link in page.locator("#gallery .case-block h3 a").all():
        box = link.bounding_box()
        assert box["x"] >= 0 and box["x"] + box["width"] <= WIDTH
        assert link.evaluate("a => a.scrollWidth <= a.clientWidth + 1")     # not clipped
    bars = page.locator("img.bar")
    assert bars.evaluate_all("bars => bars.every(b => b.clientWidth === b.naturalWidth)")   # text at 11 px


def canvas_pixel(page, x: int, y: int) -> list[int]:
    """The comparison canvas's RGB at pixel (x, y)."""
    return page.evaluate(f"Array.from(document.getElementById('cmp-canvas').getContext('2d')"
                         f".getImageData({x}, {y}, 1, 1).data).slice(0, 3)")


def shown(image: np.ndarray, x: int, y: int, exposure: float) -> np.ndarray:
    """The tone-mapped 8-bit RGB of ``image``'s pixel (x, y) at ``exposure`` (``scenes.preview``)."""
    return tone_mapped(image[y:y + 1, x:x + 1], exposure)[0, 0].astype(int)


def pick(page, case: int, model: str, view: str = "model", ev: float = 0.0) -> None:
    page.select_option("#cmp-case", str(case))
    page.select_option("#cmp-model", label=model)
    page.select_option("#cmp-view", view)
    page.fill("#cmp-ev", str(ev))


def test_picking_a_model_and_the_exposure_change_the_canvas(page, report_results):
    result = report_results[0]
    exposure = plots.reference_exposure(result)
    x, y = 5, 3
    pick(page, 0, "good")
    good = canvas_pixel(page, x, y)
    assert np.abs(good - shown(result.models["good"].image, x, y, exposure)).max() <= 1
    pick(page, 0, EVIL)
    bright = canvas_pixel(page, x, y)
    assert np.abs(bright - shown(result.models[EVIL].image, x, y, exposure)).max() <= 1
    assert sum(bright) > sum(good) + 6                                        # 1.2 against 1.01
    pick(page, 0, EVIL, ev=1.0)                                               # +1 EV: twice the exposure
    assert page.inner_text("#cmp-ev-value") == "+1 EV"
    assert np.abs(canvas_pixel(page, x, y) - shown(result.models[EVIL].image, x, y, 2 * exposure)).max() <= 1
    page.click("#cmp-toggle")                                                 # toggled to the reference
    assert np.abs(canvas_pixel(page, x, y) - shown(result.reference.radiance, x, y, 2 * exposure)).max() <= 1


def test_the_wipe_shows_the_reference_left_and_the_model_right(page, report_results):
    result = report_results[0]
    exposure = plots.reference_exposure(result)
    width = result.reference.radiance.shape[1]
    pick(page, 0, EVIL, view="wipe")
    page.fill("#cmp-wipe", "0.5")
    y = 2
    for x, image in ((2, result.reference.radiance), (width // 2 - 1, result.reference.radiance),
                     (width // 2, result.models[EVIL].image), (width - 3, result.models[EVIL].image)):
        assert np.abs(canvas_pixel(page, x, y) - shown(image, x, y, exposure)).max() <= 1, x


def hover(page, x: int, y: int, size: tuple[int, int]) -> str:
    """Hover the centre of pixel (x, y) of the canvas (``size``: its pixels, width and height); the readout."""
    box = page.locator("#cmp-canvas").bounding_box()
    page.mouse.move(box["x"] + (x + 0.5) * box["width"] / size[0], box["y"] + (y + 0.5) * box["height"] / size[1])
    return page.inner_text("#cmp-readout")


def numbers(line: str) -> list[float]:
    """The numbers after the line's colon."""
    return [float(value) for value in line.split(": ", 1)[1].replace(" %", "").split(", ")]


def test_hovering_a_pixel_shows_its_values_and_error(page, report_results):
    result = report_results[1]
    height, width = result.reference.radiance.shape[:2]
    pick(page, 1, "good")
    x, y = 7, 2
    lines = hover(page, x, y, (width, height)).splitlines()
    assert lines[0].startswith(f"pixel x {x}, y {y}") and "sr⁻¹" in lines[0]
    reference, model = result.reference.radiance[y, x], result.models["good"].image[y, x]
    assert np.allclose(numbers(lines[1]), reference, rtol=1e-3)
    assert lines[2].startswith("good: ") and np.allclose(numbers(lines[2]), model, rtol=1e-3)
    error = 100 * (plots.signed_relative_error(model[None, None], reference[None, None], np.ones((1, 1), bool)))
    assert math.isclose(numbers(lines[3])[0], float(error[0, 0]), rel_tol=5e-3)          # −2 %
    masked = hover(page, x, height - 1, (width, height)).splitlines()                    # "good" has no value
    assert masked[2] == "good: no value, no value, no value" and masked[3].endswith("no value")
    grey = canvas_pixel(page, x, height - 1)
    assert len(set(grey)) == 1 and grey[0] in (96, 128)                                 # the checker
