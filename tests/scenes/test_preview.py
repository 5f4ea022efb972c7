from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from skyref.errors import InputError
from skyref.scenes.preview import TARGET, preview_path, write_preview

RNG = np.random.default_rng(5)
H, W = 9, 13


def pixels(path) -> np.ndarray:
    with Image.open(path) as image:
        assert image.format == "PNG" and image.mode == "RGB"
        return np.asarray(image)


def sky(scale: float = 1.0) -> np.ndarray:
    return scale * RNG.lognormal(size=(H, W, 3)) * np.array([0.3, 0.5, 1.0])


def test_preview_path_sits_beside_the_exr():
    assert preview_path("out/sky.exr") == Path("out/sky.png")


def test_preview_is_an_8_bit_png_of_the_image_size(tmp_path):
    path = tmp_path / "sky.png"
    write_preview(path, sky())
    image = pixels(path)
    assert image.shape == (H, W, 3) and image.dtype == np.uint8
    assert list(tmp_path.iterdir()) == [path]


def test_an_all_black_image_gives_a_black_png(tmp_path):
    path = tmp_path / "black.png"
    assert write_preview(path, np.zeros((H, W, 3))) == 1.0
    assert not pixels(path).any()


def test_brighter_radiance_gives_brighter_pixels(tmp_path):
    ramp = np.broadcast_to(np.geomspace(1e-4, 1e3, W)[None, :, None], (H, W, 3))
    write_preview(tmp_path / "ramp.png", ramp, exposure=2.0)
    image = pixels(tmp_path / "ramp.png").astype(int)
    assert (np.diff(image, axis=1) >= 0).all()
    assert image[0, 0, 0] <= 1 and image[0, -1, 0] == 255 and len(np.unique(image)) > W // 2
    image = sky()
    write_preview(tmp_path / "dim.png", image, exposure=1.0)
    write_preview(tmp_path / "bright.png", 1.5 * image, exposure=1.0)
    dim, bright = pixels(tmp_path / "dim.png").astype(int), pixels(tmp_path / "bright.png").astype(int)
    assert (bright >= dim).all() and (bright > dim).mean() > 0.5


def test_auto_exposure_puts_the_95th_percentile_at_the_target(tmp_path):
    grey = np.repeat(RNG.lognormal(sigma=2.0, size=(40, 50, 1)), 3, axis=2)
    grey[:10] = 0.0  # masked pixels do not count
    write_preview(tmp_path / "grey.png", grey)
    lit = pixels(tmp_path / "grey.png")[10:, :, 0]
    assert abs(np.percentile(lit, 95) - 255 * TARGET) <= 1.0


def test_auto_exposure_ignores_the_overall_scale(tmp_path):
    image = sky()
    k = write_preview(tmp_path / "a.png", image)
    assert write_preview(tmp_path / "b.png", 1e4 * image) == pytest.approx(k / 1e4)
    np.testing.assert_array_equal(pixels(tmp_path / "a.png"), pixels(tmp_path / "b.png"))


def test_a_given_exposure_is_used(tmp_path):
    write_preview(tmp_path / "a.png", np.full((2, 3, 3), 0.5), exposure=2.0)
    # x = 1 → Reinhard 0.5 → sRGB 0.7354 → 188
    assert (pixels(tmp_path / "a.png") == 188).all()


@pytest.mark.parametrize("field, radiance, exposure", [
    ("radiance", np.ones((H, W)), None),
    ("radiance", np.full((H, W, 3), np.nan), None),
    ("radiance", np.full((H, W, 3), np.inf), None),
    ("exposure", np.ones((H, W, 3)), 0.0),
])
def test_bad_input_is_refused(tmp_path, field, radiance, exposure):
    with pytest.raises(InputError) as error:
        write_preview(tmp_path / "bad.png", radiance, exposure)
    assert error.value.field == field
    assert list(tmp_path.iterdir()) == []


def test_a_failing_save_leaves_no_file(tmp_path, monkeypatch):
    def failing_save(self, target, format):
        Path(target).write_bytes(b"\x89PNG half")
        raise OSError("disk full")

    monkeypatch.setattr(Image.Image, "save", failing_save)
    with pytest.raises(OSError, match="disk full"):
        write_preview(tmp_path / "sky.png", sky())
    assert list(tmp_path.iterdir()) == []


def test_the_polarisation_preview_is_degree_as_brightness_and_angle_as_hue():
    import colorsys

    from skyref.scenes.preview import polarisation_image, polarisation_path

    hue = np.linspace(0, 1, 24, endpoint=False)
    chi = np.pi * hue                                           # the angle of polarisation, 0–180°
    degree = np.linspace(0.05, 0.95, 24)
    radiance = np.full((1, 24, 3), 2.0)
    q = (2.0 * degree * np.cos(2 * chi))[None, :, None] * np.ones(3)
    u = (2.0 * degree * np.sin(2 * chi))[None, :, None] * np.ones(3)
    expected = 255 * np.array([colorsys.hsv_to_rgb(h, 1.0, v) for h, v in zip(hue, degree)])
    np.testing.assert_allclose(polarisation_image(radiance, q, u)[0], expected, atol=0.51)
    dark = polarisation_image(np.zeros((1, 1, 3)), np.ones((1, 1, 3)), np.zeros((1, 1, 3)))
    assert not dark.any()                                         # no intensity: black, not NaN
    assert polarisation_path("out/sky.exr").name == "sky.polarisation.png"
