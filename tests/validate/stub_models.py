"""Made-up sky models for the contract's tests, named by path as a user's would be
(``tests/atmosphere/models/stub_models.py:GOOD``): ``GOOD`` keeps the contract, ``ZEROS`` returns a
black sky on Mars instead of raising NotCovered, ``NO_NAN`` gives values for NaN directions."""

import numpy as np

from skyref.atmosphere.models.base import SKY, mode_radiance


class Sky:
    """The scattering coefficient at the observer times 8 km over 4π (sr⁻¹ per unit solar irradiance)
    in every direction, NaN for NaN directions; ``fault`` ("zeros", "no-nan") breaks one rule."""

    description = "a made-up sky for the contract's tests"
    capabilities = frozenset({SKY})

    def __init__(self, fault: str = ""):
        self.name = f"stub-{fault or 'good'}"
        self.fault = fault

    def sky_radiance(self, case, directions):
        d = np.asarray(directions, dtype=float)
        beta = np.zeros(len(case.wavelengths)) + case.atmosphere.scattering_coefficient(case.observer_altitude,
                                                                                        case.wavelengths)
        if self.fault == "zeros" and case.atmosphere.name == "mars":
            beta = 0.0 * beta
        per_unit = np.ones(d.shape[:-1] + (1,)) * beta * 8000.0 / (4 * np.pi)
        if self.fault != "no-nan":
            per_unit[~np.all(np.isfinite(d), axis=-1)] = np.nan
        return mode_radiance(case, per_unit)


GOOD, ZEROS, NO_NAN = Sky(), Sky("zeros"), Sky("no-nan")
