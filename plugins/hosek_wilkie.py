"""Hosek & Wilkie 2012, the analytic sky-dome model, rendered by Mitsuba 3's ``sunsky`` emitter.

L. Hošek, A. Wilkie, "An Analytic Model for Full Spectral Sky-Dome Radiance", ACM
Transactions on Graphics 31(4), article 95 (SIGGRAPH 2012). The model fits, per
wavelength, the radiance of a brute-force simulated clear sky to an extended
Perez formula in (θ view zenith angle, γ angle to the sun) with coefficients
interpolated in solar elevation, turbidity T ∈ [1, 10] and ground albedo ∈ [0, 1].
Mitsuba's ``sunsky`` emitter (3.9) evaluates the spectral datasets it ships
(``data/sunsky/sunsky_datasets.bin``) at 11 nodes, 320, 360, …, 720 nm, and
interpolates linearly between them; it is zero at and above 720 nm, below the
horizon and for a sun below the horizon. Its local frame is z-up
(``Frame3f::cos_theta``), which is our observer frame (+Z zenith), so no
``to_world`` is needed: ``sun_direction`` is ``case.sun_direction`` as is.

How a Case is evaluated (``HosekWilkie.sky_radiance``):

- Scene: the ``sunsky`` sky alone (``sun_scale`` 0: the solar disc is not sky) in
  vacuum, no shapes, no medium, integrator ``{"type": "path", "max_depth": 1}``
  (a camera ray escapes and returns the emitter's radiance), sensor
  ``skyref_directions`` with the finite, upper-hemisphere directions.
- Always rendered in Mitsuba's *spectral* variant, in both modes: the RGB
  ``sunsky`` uses Hosek's RGB dataset, which is not radiance at any wavelength.
  The spectral radiance L_k (W m⁻² sr⁻¹ nm⁻¹) is rendered at the nodes it needs,
  one render per node, through a ``specfilm`` with a single box band
  [λ_k − 2⁻⁸ nm, λ_k] of response 1 (the band edges are exact in float32): the
  sensor samples all four wavelengths of a ray inside the band, so the film's
  ∫SRF·L dλ divided by 2⁻⁸ nm is L at the node up to the slope of the segment
  left of it times 2⁻⁸ nm (< 10⁻⁴ relative; the band lies left of the node
  because ``sunsky`` is zero at 720 nm itself). The emitter is analytic and the
  directions sensor gives every sample of a pixel the same direction, so one
  sample per pixel is exact: there is no Monte Carlo noise (spp = 1, seed 0).
  Between nodes the spectrum is interpolated linearly, exactly as ``sunsky``
  does, and it is zero above 720 nm (for a flat spectrum that loses 0.014 % of
  Y and 0.04 % of X, less for a blue sky). Why not Mitsuba's ``hdrfilm`` XYZ
  directly: it samples the wavelengths by Monte Carlo, ≈ 1 % standard error in
  X and Z at 512 samples per pixel and 0.06 % at 131072, where the
  node renders are exact with one. ``use_mode("spectral")`` is called at the start of each evaluation
  and the variant that was current before is restored afterwards.
- Units. ``sunsky``'s spectral radiance is in W m⁻² sr⁻¹ nm⁻¹ (Mitsuba's
  documentation; checked in the tests against the emitter's own ``eval`` and
  against a single-scattering magnitude). It is the sky lit by the solar
  spectrum Hosek & Wilkie's simulation used: :data:`SOLAR_RADIANCE` at the 11
  nodes ("the data from the Preetham paper, extended into the UV range",
  ArHosekSkyModel.c, ``originalSolarRadianceTable``), a disc-mean solar
  radiance (W m⁻² sr⁻¹ nm⁻¹). Times the solid angle of the sun at 1 au
  (:data:`SUN_SOLID_ANGLE`, 6.79e-5 sr) it is an extraterrestrial irradiance that
  agrees with ASTM G173 (smoothed over the model's 40 nm node spacing) within
  6 % over 400–720 nm (+5 % at 480, −6 % at 560 nm) and is 18 % lower at 360 nm.
  Which disc the simulation used is not documented: ArHosekSkyModel.c draws its
  sun 0.51° wide (Ω 9 % smaller), Mitsuba 0.5358°; so this normalisation is
  uncertain by about that much.
- Two ways to meet our units (the constructor's ``sun``):

  ``"astm-g173"`` (default, :data:`MODEL`): ``sunsky``'s radiance is taken as the
  model's sky under our sun. Spectral mode: L(λ) on ``case.wavelengths``,
  reduced to absolute CIE XYZ and linear Rec.709 by
  ``skyref.atmosphere.spectrum`` (the same sums as every model; Mitsuba's
  ``hdrfilm`` XYZ of the same sky times ``cie_y_normalisation()`` agrees, see
  the tests). Rgb mode: L(λ) at 680/550/440 nm divided by the ASTM G173
  irradiance smoothed with the triangle of half-width 40 nm centred on λ (the
  model's spectral resolution: its nodes are 40 nm apart and its solar table
  is smooth, so G173's Fraunhofer lines must not enter the per-unit value;
  1.488, 1.852, 1.827 W m⁻² nm⁻¹, against 1.494, 1.863, 1.830 unsmoothed).
  The difference between the simulation's sun and G173 counts as model error.

  ``"hosek-wilkie"``: the radiance per unit irradiance of the model's own sun,
  r_k = L_k / (SOLAR_RADIANCE_k · SUN_SOLID_ANGLE) at the nodes, interpolated
  linearly; rgb mode returns r(λ), spectral mode relights it with G173
  (``base.mode_radiance``), using that the sky's radiance is linear in the
  solar irradiance at each wavelength. This removes the solar-spectrum
  difference from the score, at the price of the Ω uncertainty above.
- Parameters from the Case. Sun: ``case.sun_direction``; elevation ≤ 0 is
  ``NotCovered`` (the model is zero there). Albedo: the atmosphere's
  ``ground_albedo``. Turbidity (:func:`turbidity`): ``atmosphere.models.turbidity``'s
  (the definition Preetham's model uses too): the T of the atmosphere's
  ``TurbidityAerosol`` when that is its only haze (non-Rayleigh scatterer), else the
  equivalent T = (τ_m + τ_h)/τ_m (Preetham 1999's definition) at 550 nm of the
  vertical columns above the observer (Preetham's model takes them from the
  ground): τ_m the extinction of the constituents with a Rayleigh phase, τ_h that
  of the other scattering constituents; absorbers without a phase (ozone) count in
  neither. T outside [1, 10] is ``NotCovered`` (no clamping: the datasets end there).
- Not covered, because the model describes none of them: a planet that is not
  Earth (ground radius outside 6300–6450 km, or a vertical Rayleigh optical
  depth at 550 nm outside 0.07–0.14: our Earth presets have 0.092–0.108), an
  observer above ``MAX_OBSERVER_ALTITUDE_M`` (1000 m: the model is for a ground
  observer). Per pixel: NaN directions give NaN, and so do directions below the
  horizon, where ``sunsky`` returns 0 for lack of a model.

Cost: rgb mode renders 4 nodes (440, 520, 560, 680 nm), spectral mode 10 (360–720 nm); a film
width not seen before compiles one kernel per node, once per machine (Dr.Jit's kernel cache).
The timings are in ``benchmarks/README.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from skyref.atmosphere.models.base import SKY, NotCovered, mode_radiance, require, unit_directions, valid_directions
from skyref.atmosphere.models.turbidity import scatterers, vertical_depths_550
from skyref.atmosphere.models.turbidity import turbidity as atmosphere_turbidity
from skyref.atmosphere.spectrum import cie_xyz, solar_irradiance, xyz_to_rec709
from skyref.errors import InputError

NAME = "hosek-wilkie-2012"

NODES_NM = tuple(320.0 + 40.0 * k for k in range(11))
"""The wavelengths (nm) of ``sunsky``'s spectral datasets; linear in between, 0 from 720 nm on."""

SOLAR_RADIANCE = (7500.0, 12500.0, 21127.5, 26760.5, 30663.7, 27825.0, 25503.8, 25134.2, 23212.1,
                  21526.7, 19870.8)
"""Extraterrestrial solar radiance (W m⁻² sr⁻¹ nm⁻¹) at :data:`NODES_NM` of Hosek & Wilkie's
simulation (ArHosekSkyModel.c, ``originalSolarRadianceTable``: Preetham 1999's, extended to the UV)."""

SOLAR_RADIUS_M = 6.957e8
"""Nominal solar radius (IAU 2015 Resolution B3), m."""

ASTRONOMICAL_UNIT_M = 1.495978707e11
"""The astronomical unit (IAU 2012 Resolution B2), m."""

SUN_SOLID_ANGLE = 2.0 * math.pi * (1.0 - math.sqrt(1.0 - (SOLAR_RADIUS_M / ASTRONOMICAL_UNIT_M) ** 2))
"""Solid angle of the solar disc at 1 au, sr (6.794e-5: angular diameter 0.533°)."""

BAND_NM = 2.0 ** -8
"""Width (nm) of the specfilm band that samples the spectrum left of a node (exact in float32)."""

SMOOTHING_NM = 40.0
"""Half-width (nm) of the triangle that smooths ASTM G173 for the rgb divisor (the node spacing)."""

TURBIDITY_RANGE = (1.0, 10.0)
"""Turbidities the datasets cover; outside is ``NotCovered`` (no clamping)."""

EARTH_RADIUS_RANGE_M = (6.30e6, 6.45e6)
"""Ground radii (m) taken as Earth's: the model describes Earth's sky only."""

RAYLEIGH_DEPTH_RANGE = (0.07, 0.14)
"""Vertical Rayleigh optical depths at 550 nm taken as Earth's air (the Earth presets have 0.092–0.108)."""

MAX_OBSERVER_ALTITUDE_M = 1000.0
"""Highest observer altitude (m) covered: the model is for an observer on the ground."""

SUNS = ("astm-g173", "hosek-wilkie")
"""The two ways to meet our units (``HosekWilkie.sun``, module docstring)."""

INTEGRATOR = {"type": "path", "max_depth": 1}
"""A camera ray escapes and returns the emitter's radiance."""

SPP = 1
"""Samples per pixel: the emitter is analytic and every sample of a pixel has the same direction, so one is exact."""

DESCRIPTION = (
    "Hosek & Wilkie 2012 (L. Hošek, A. Wilkie, 'An Analytic Model for Full Spectral Sky-Dome "
    "Radiance', ACM TOG 31(4), SIGGRAPH 2012): an extended Perez formula in view zenith angle and "
    "angle to the sun whose coefficients were fitted, per wavelength (320-720 nm every 40 nm), to "
    "brute-force simulated clear skies and are interpolated in solar elevation, turbidity 1-10 and "
    "ground albedo; evaluated with Mitsuba 3's sunsky emitter and its shipped datasets (sky only, "
    "no solar disc), in Mitsuba's spectral variant, turbidity from the atmosphere's Preetham "
    "aerosol when that is its only haze, or its equivalent (tau_m + tau_h)/tau_m at 550 nm of the "
    "columns above the observer.")


# --- the model's sun and ours --------------------------------------------------------------------

def hosek_solar_irradiance(wavelength_nm: Any) -> np.ndarray:
    """Extraterrestrial solar irradiance of Hosek & Wilkie's simulation.

    :data:`SOLAR_RADIANCE` · :data:`SUN_SOLID_ANGLE`, linear between the nodes, 0 outside 320–720 nm.

    Parameters
    ----------
    wavelength_nm : array_like
        Wavelengths (nm), any shape.

    Returns
    -------
    numpy.ndarray
        Irradiance (W m⁻² nm⁻¹), the shape of ``wavelength_nm``.
    """
    return np.interp(np.asarray(wavelength_nm, dtype=float), NODES_NM, SOLAR_RADIANCE,
                     left=0.0, right=0.0) * SUN_SOLID_ANGLE


def smoothed_solar_irradiance(wavelength_nm: Any, half_width_nm: float = SMOOTHING_NM) -> np.ndarray:
    """ASTM G173 irradiance averaged with a triangle centred on each wavelength.

    1 nm bands, each weighted by the triangle at its centre.

    Parameters
    ----------
    wavelength_nm : array_like
        Wavelengths (nm), scalar or shape (N,).
    half_width_nm : float
        Half-width of the triangle (nm), default :data:`SMOOTHING_NM`.

    Returns
    -------
    numpy.ndarray
        Smoothed irradiance (W m⁻² nm⁻¹), shape (N,) (1 for a scalar).
    """
    wavelengths = np.atleast_1d(np.asarray(wavelength_nm, dtype=float))
    n = int(round(half_width_nm))
    offsets = np.arange(-n, n) + 0.5
    weights = 1.0 - np.abs(offsets) / half_width_nm
    return np.array([np.sum(weights * solar_irradiance(w + offsets)) / np.sum(weights) for w in wavelengths])


def interpolation_matrix(wavelength_nm: Any) -> np.ndarray:
    """Weights of the nodes in ``sunsky``'s linear interpolation.

    Parameters
    ----------
    wavelength_nm : array_like
        Wavelengths (nm), scalar or shape (nλ,).

    Returns
    -------
    numpy.ndarray
        Weights (dimensionless), shape (nλ, 11); rows 0 outside 320–720 nm.
    """
    wavelengths = np.atleast_1d(np.asarray(wavelength_nm, dtype=float))
    eye = np.eye(len(NODES_NM))
    return np.stack([np.interp(wavelengths, NODES_NM, eye[k], left=0.0, right=0.0)
                     for k in range(len(NODES_NM))], axis=-1)


# --- parameters from the Case ---------------------------------------------------------------------

def turbidity(atmosphere: Any, observer_altitude: float = 0.0) -> float:
    """Hosek–Wilkie's turbidity T for an atmosphere (NotCovered if the model does not describe it).

    ``atmosphere.models.turbidity.turbidity`` of the columns above ``observer_altitude`` (m): the T
    of its ``TurbidityAerosol`` if that is its only haze (all with one T), otherwise
    (τ_m + τ_h)/τ_m at 550 nm. Also checks that the planet is Earth-like (ground radius, Rayleigh
    optical depth above the observer).

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    observer_altitude : float
        Observer altitude above the ground (m).

    Returns
    -------
    float
        T, dimensionless, in :data:`TURBIDITY_RANGE`.

    Raises
    ------
    NotCovered
        If the planet is not Earth-like (:data:`EARTH_RADIUS_RANGE_M`, no Rayleigh constituent,
        :data:`RAYLEIGH_DEPTH_RANGE`) or T lies outside :data:`TURBIDITY_RANGE`.
    """
    low, high = EARTH_RADIUS_RANGE_M
    require(NAME, low <= atmosphere.ground_radius <= high,
            f"the model describes Earth's sky; ground radius {atmosphere.ground_radius:.0f} m "
            f"is outside {low:.0f}-{high:.0f} m")
    rayleigh, _ = scatterers(atmosphere)
    require(NAME, bool(rayleigh), "the atmosphere has no Rayleigh (molecular) constituent")
    tau_rayleigh, _ = vertical_depths_550(atmosphere, observer_altitude)
    low, high = RAYLEIGH_DEPTH_RANGE
    require(NAME, low <= tau_rayleigh <= high,
            f"vertical Rayleigh optical depth {tau_rayleigh:.4f} at 550 nm is not Earth's "
            f"({low}-{high})")
    t, source = atmosphere_turbidity(atmosphere, observer_altitude)
    low, high = TURBIDITY_RANGE
    require(NAME, low <= t <= high, f"turbidity {t:.3f} ({source}) is outside the datasets' {low:g}-{high:g}")
    return float(t)


def sunsky_dict(case: Any) -> dict[str, Any]:
    """The ``sunsky`` emitter of a Case: its sky only (``sun_scale`` 0), in the observer frame.

    Parameters
    ----------
    case : Case
        The Case (sun direction and elevation, observer altitude (m), atmosphere).

    Returns
    -------
    dict
        The emitter's Mitsuba dictionary (turbidity from :func:`turbidity`, albedo the ground's).

    Raises
    ------
    NotCovered
        If the sun is at or below the horizon, the observer above :data:`MAX_OBSERVER_ALTITUDE_M`,
        or :func:`turbidity` does not cover the atmosphere.
    """
    require(NAME, case.sun_elevation > 0.0,
            f"sun elevation {math.degrees(case.sun_elevation):.2f} deg: the model is zero with the sun "
            "at or below the horizon")
    require(NAME, case.observer_altitude <= MAX_OBSERVER_ALTITUDE_M,
            f"observer altitude {case.observer_altitude:g} m: the model is for an observer on the "
            f"ground (<= {MAX_OBSERVER_ALTITUDE_M:g} m)")
    return {"type": "sunsky", "sun_direction": [float(c) for c in case.sun_direction],
            "turbidity": turbidity(case.atmosphere, case.observer_altitude),
            "albedo": float(case.atmosphere.ground_albedo), "sun_scale": 0.0, "sky_scale": 1.0}


# --- rendering ------------------------------------------------------------------------------------

class _SpectralVariant:
    """``use_mode("spectral")`` for a block; the previous variant (and our plugins) restored after."""

    def __enter__(self):
        """Remember the current variant and switch to the spectral one."""
        import mitsuba as mi

        from skyref.plugins import use_mode

        self.previous = mi.variant()
        use_mode("spectral")

    def __exit__(self, *exc):
        """Restore the previous variant (with our plugins when it is one of ``VARIANTS``)."""
        import mitsuba as mi

        from skyref.plugins import VARIANTS, use_mode

        if self.previous is not None and self.previous != mi.variant():
            modes = {variant: mode for mode, variant in VARIANTS.items()}
            if self.previous in modes:
                use_mode(modes[self.previous])
            else:
                mi.set_variant(self.previous)
        return False


def render_nodes(emitter: dict[str, Any], directions: np.ndarray, nodes_nm: Any) -> np.ndarray:
    """Spectral radiance of an emitter along directions, rendered at each wavelength.

    Rendered through the ``skyref_directions`` sensor and a one-band ``specfilm``
    [λ − BAND_NM, λ] (module docstring), in Mitsuba's spectral variant.

    Parameters
    ----------
    emitter : dict
        The emitter's Mitsuba dictionary.
    directions : numpy.ndarray
        Unit directions in the observer frame, shape (N, 3).
    nodes_nm : array_like
        Wavelengths (nm) to render, shape (K,).

    Returns
    -------
    numpy.ndarray
        Spectral radiance (W m⁻² sr⁻¹ nm⁻¹), shape (N, K).
    """
    directions = np.asarray(directions, dtype=float)
    nodes = [float(w) for w in np.atleast_1d(nodes_nm)]
    if len(directions) == 0 or not nodes:
        return np.zeros((len(directions), len(nodes)))
    with _SpectralVariant():
        import mitsuba as mi

        from skyref.plugins.sensors import directions_property

        sky = mi.load_dict(emitter)
        text = directions_property(directions)
        columns = []
        for node in nodes:
            scene = mi.load_dict({
                "type": "scene", "integrator": dict(INTEGRATOR), "sky": sky,
                "sensor": {"type": "skyref_directions", "directions": text,
                           "sampler": {"type": "independent", "sample_count": SPP},
                           "film": {"type": "specfilm", "width": len(directions), "height": 1,
                                    "rfilter": {"type": "box"}, "component_format": "float32",
                                    "band": {"type": "spectrum",
                                             "value": [(node - BAND_NM, 1.0), (node, 1.0)]}}}},
                parallel=False)   # the Python sensor needs the GIL in the loading thread (scenes.sky)
            image = np.array(mi.render(scene, spp=SPP, seed=0), dtype=np.float64)
            columns.append(image.reshape(len(directions), -1)[:, 0] / BAND_NM)
    return np.stack(columns, axis=-1)


def node_radiance(case: Any, directions: np.ndarray, wavelength_nm: Any,
                  emitter: dict[str, Any] | None = None) -> np.ndarray:
    """``sunsky``'s spectral radiance at :data:`NODES_NM` of a Case's sky along directions.

    Only the nodes that ``wavelength_nm`` interpolates from are rendered, the others are 0.

    Parameters
    ----------
    case : Case
        The Case.
    directions : numpy.ndarray
        Unit upper-hemisphere directions in the observer frame, shape (N, 3).
    wavelength_nm : array_like
        Wavelengths (nm) the radiance will be interpolated at.
    emitter : dict, optional
        The Case's ``sunsky_dict`` if already made.

    Returns
    -------
    numpy.ndarray
        Spectral radiance (W m⁻² sr⁻¹ nm⁻¹), shape (N, 11).

    Raises
    ------
    NotCovered
        If ``sunsky_dict`` does not cover the Case (``emitter`` not given).
    """
    emitter = sunsky_dict(case) if emitter is None else emitter
    needed = np.flatnonzero(np.any(interpolation_matrix(wavelength_nm) != 0.0, axis=0))
    nodes = np.zeros((len(directions), len(NODES_NM)))
    nodes[:, needed] = render_nodes(emitter, directions, np.array(NODES_NM)[needed])
    return nodes


# --- the model ------------------------------------------------------------------------------------

@dataclass(frozen=True)
class HosekWilkie:
    """The Hosek–Wilkie 2012 sky through Mitsuba's ``sunsky`` (module docstring).

    ``sun``: "astm-g173" (``sunsky``'s radiance is the sky under our sun) or "hosek-wilkie"
    (per unit irradiance of the model's own sun, relit with G173 in spectral mode).
    """

    sun: str = "astm-g173"
    name: str = NAME
    description: str = DESCRIPTION
    capabilities: frozenset = frozenset({SKY})

    def __post_init__(self):
        """Check ``sun``: InputError unless it is one of :data:`SUNS`."""
        if self.sun not in SUNS:
            raise InputError("sun", self.sun, f"must be one of {', '.join(SUNS)}")

    def sky_radiance(self, case: Any, directions: Any) -> np.ndarray:
        """Sky radiance in the Case's mode units along directions.

        Parameters
        ----------
        case : Case
            The Case.
        directions : array_like
            Directions in the observer frame, shape (..., 3).

        Returns
        -------
        numpy.ndarray
            Radiance in the Case's mode units, shape (..., 3); NaN for NaN directions and for
            directions below the horizon.

        Raises
        ------
        NotCovered
            If the model does not cover the Case (module docstring), before anything is rendered.
        """
        unit = unit_directions(directions)
        emitter = sunsky_dict(case)  # NotCovered before anything is rendered
        flat = unit.reshape(-1, 3)
        sky = valid_directions(flat)
        sky[sky] = flat[sky, 2] >= 0.0
        out = np.full((len(flat), 3), np.nan)
        if sky.any():
            wavelengths = np.asarray(case.wavelengths, dtype=float)
            nodes = node_radiance(case, flat[sky], wavelengths, emitter)
            out[sky] = self._mode_values(case, nodes, interpolation_matrix(wavelengths), wavelengths)
        return out.reshape(unit.shape)

    def _mode_values(self, case: Any, nodes: np.ndarray, weights: np.ndarray,
                     wavelengths: np.ndarray) -> np.ndarray:
        """Mode units from the node radiances (N, 11) (W m⁻² sr⁻¹ nm⁻¹)."""
        if self.sun == "hosek-wilkie":
            e_nodes = hosek_solar_irradiance(NODES_NM)
            per_unit = np.divide(nodes, e_nodes, out=np.zeros_like(nodes), where=e_nodes > 0)
            return mode_radiance(case, per_unit @ weights.T)
        spectrum = nodes @ weights.T
        if case.mode == "rgb":
            return spectrum / smoothed_solar_irradiance(wavelengths)
        return xyz_to_rec709(cie_xyz(spectrum, wavelengths))


MODEL = HosekWilkie()
"""The registry's ``hosek-wilkie-2012`` (sun "astm-g173")."""

__all__ = ["MODEL", "HosekWilkie", "NotCovered", "turbidity", "sunsky_dict", "render_nodes", "node_radiance",
           "hosek_solar_irradiance", "smoothed_solar_irradiance", "interpolation_matrix"]
