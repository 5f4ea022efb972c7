import numpy as np
import pytest

from skyref.atmosphere.presets import (PRESET_DIR, atmosphere_from_toml, atmosphere_to_toml, load_atmosphere,
                                       preset_names, save_atmosphere, with_turbidity)
from skyref.errors import InputError

BRUNETON = (PRESET_DIR / "earth-bruneton.toml").read_text()
RGB = np.array([680.0, 550.0, 440.0])


def test_the_contract_presets_exist():
    assert {"earth-bruneton", "earth-preetham", "earth-physical", "mars"} <= set(preset_names())


@pytest.mark.parametrize("name", preset_names())
def test_every_preset_round_trips_through_toml(name, tmp_path):
    atmosphere = load_atmosphere(name)
    assert atmosphere_from_toml(atmosphere_to_toml(atmosphere)) == atmosphere
    save_atmosphere(atmosphere, tmp_path / "copy.toml")
    assert load_atmosphere(tmp_path / "copy.toml") == atmosphere
    assert [p.name for p in tmp_path.iterdir()] == ["copy.toml"]  # no temporary left behind


def test_bruneton_coefficients_are_those_of_the_paper():
    atmosphere = load_atmosphere("earth-bruneton")
    assert (atmosphere.ground_radius, atmosphere.top_radius, atmosphere.ground_albedo) == (6360e3, 6420e3, 0.1)
    rayleigh, aerosol, ozone = (atmosphere.constituent(n) for n in ("rayleigh", "aerosol", "ozone"))
    np.testing.assert_allclose(rayleigh.scattering(RGB), [5.802e-6, 13.558e-6, 33.1e-6], rtol=3e-4)
    np.testing.assert_allclose(aerosol.scattering(RGB), 3.996e-6, rtol=1e-12)
    np.testing.assert_allclose(aerosol.extinction(RGB), 4.44e-6, rtol=1e-12)
    np.testing.assert_allclose(ozone.absorption(RGB), [0.650e-6, 1.881e-6, 0.085e-6], rtol=2e-3)
    assert aerosol.phase.to_dict() == {"type": "henyey_greenstein", "g": 0.8}
    assert rayleigh.density.scale_height == 8000.0 and aerosol.density.scale_height == 1200.0
    assert ozone.density.breakpoints == (10e3, 25e3, 40e3)


def test_turbidity_changes_the_preetham_aerosol_only():
    clear, hazy = load_atmosphere("earth-preetham", turbidity=2.0), load_atmosphere("earth-preetham", turbidity=8.0)
    assert np.all(hazy.constituent("aerosol").scattering(RGB) > 2 * clear.constituent("aerosol").scattering(RGB))
    np.testing.assert_array_equal(hazy.constituent("rayleigh").scattering(RGB),
                                  clear.constituent("rayleigh").scattering(RGB))
    with pytest.raises(InputError, match="turbidity"):
        with_turbidity(load_atmosphere("earth-bruneton"), 3.0)


@pytest.mark.parametrize("old, new, field", [
    ("scale_height = 8000.0", "scale_height = -8000.0", "density.scale_height"),
    ("scale_height = 1200.0", "scale_height = nan", "density.scale_height"),
    ("g = 0.8", "g = 1.0", "phase.g"),
    ("g = 0.8", "g = -1.5", "phase.g"),
    ("top_radius = 6420000.0", "top_radius = 6360000.0", "planet.top_radius"),
    ("ground_albedo = 0.1", "ground_albedo = 1.5", "planet.ground_albedo"),
    ("ground_albedo = 0.1", "ground_albedo = nan", "planet.ground_albedo"),
    ('name = "ozone"', 'name = "rayleigh"', "constituents.name"),
    ('type = "rayleigh"', 'type = "raleigh"', "constituents[0].phase.type"),
    ("[planet]", "[planet", "atmosphere"),
])
def test_bad_atmospheres_name_the_field_and_value(old, new, field):
    assert old in BRUNETON
    with pytest.raises(InputError) as error:
        atmosphere_from_toml(BRUNETON.replace(old, new, 1))
    assert error.value.field == field
    assert str(error.value).startswith(field) and "\n" not in str(error.value)


def test_unknown_preset_and_missing_file():
    with pytest.raises(InputError, match="unknown preset"):
        load_atmosphere("earth-brunetn")
    with pytest.raises(InputError, match="no such file"):
        load_atmosphere("/nonexistent/sky.toml")


@pytest.mark.parametrize("old, new, field, hint", [
    ('name = "earth-bruneton"', 'nmae = "earth-bruneton"', "nmae", "did you mean name?"),
    ("ground_albedo = 0.1", "ground_albdo = 0.1", "planet.ground_albdo", "did you mean ground_albedo?"),
    ("top_radius = 6420000.0", "top_radius = 6420000.0\ncolour = 1", "planet.colour", "valid keys: ground_albedo, "
                                                                                       "ground_radius, top_radius"),
    ('name = "aerosol"', 'nam = "aerosol"', "constituents[1].nam", "did you mean name?"),
    ("scale_height = 1200.0", "scale_heigth = 1200.0", "constituents[1].density.scale_heigth",
     "did you mean scale_height?"),
    ("value = 3.996e-6", "valeu = 3.996e-6", "constituents[1].scattering.valeu", "did you mean value?"),
    ("number_density = 5.374e18", "number_densty = 5.374e18", "constituents[2].absorption.number_densty",
     "did you mean number_density?"),
    ("g = 0.8", "g = 0.8, depolarisation = 0.03", "constituents[1].phase.depolarisation", "valid keys: g, type"),
    ('phase = { type = "rayleigh" }', 'phase = { type = "rayleigh", depolarization = 0.03 }',
     "constituents[0].phase.depolarization", "did you mean depolarisation?"),
])
def test_an_unknown_key_in_any_table_names_its_path_and_the_nearest_key(old, new, field, hint):
    """Strict TOML (issue 15): a typo is an error, never a silent default (``ground_albdo`` once
    made the albedo 0)."""
    assert old in BRUNETON
    with pytest.raises(InputError) as error:
        atmosphere_from_toml(BRUNETON.replace(old, new, 1))
    message = str(error.value)
    assert error.value.field == field and message.startswith(f"{field} = ")
    assert f"unknown {'key' if '.' in field else 'top-level key'} ({hint})" in message and "\n" not in message


def test_the_typo_of_issue_15_is_one_line():
    with pytest.raises(InputError) as error:
        atmosphere_from_toml(BRUNETON.replace("ground_albedo = 0.1", "ground_albdo = 0.9"))
    assert str(error.value) == "planet.ground_albdo = 0.9: unknown key (did you mean ground_albedo?)"


def test_a_misspelt_table_is_named_in_a_short_line():
    """A misspelt ``[[constituents]]`` holding tabulated values: its value is abbreviated."""
    mars = (PRESET_DIR / "mars.toml").read_text().replace('[[constituents]]\nname = "dust"',
                                                          '[[constituent]]\nname = "dust"')
    with pytest.raises(InputError, match=r"^constituent = \[.*\]: unknown top-level key \(did you mean "
                                         r"constituents\?\)$") as error:
        atmosphere_from_toml(mars)
    assert len(str(error.value)) < 200


@pytest.mark.parametrize("old, new, field, reason", [
    ('density = { type = "exponential", scale_height = 8000.0 }', "density = 8000.0",
     "constituents[0].density", "must be a table"),
    ('type = "henyey_greenstein"', 'type = "henyey_greenstien"', "constituents[1].phase.type",
     "did you mean henyey_greenstein?"),
    ('type = "ozone"', 'type = ["ozone"]', "constituents[2].absorption.type", "must be one of"),
])
def test_a_malformed_table_names_its_path(old, new, field, reason):
    assert old in BRUNETON
    with pytest.raises(InputError) as error:
        atmosphere_from_toml(BRUNETON.replace(old, new, 1))
    assert error.value.field == field and reason in str(error.value)


def test_every_shipped_preset_file_passes_the_strict_loader():
    for path in sorted(PRESET_DIR.glob("*.toml")):
        assert atmosphere_from_toml(path.read_text(), source=path.name).name == path.stem
