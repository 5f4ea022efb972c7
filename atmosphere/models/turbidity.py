"""The turbidity T of an atmosphere, the parameter of Preetham's and Hosek–Wilkie's skies.

One definition, shared by every model that takes a turbidity:

- The vertical optical depths at 550 nm from ``altitude`` (m) to the top of the atmosphere
  (``vertical_depths_550``): τ_m of the molecular constituents (those with a Rayleigh phase) and
  τ_h of the haze (the other scattering constituents), each their extinction, absorption
  included. Constituents without a phase (absorbers such as ozone) count in neither.
- The given T (``given_turbidity``): an atmosphere whose haze is made only of
  ``TurbidityAerosol`` constituents, all with one T, has that T.
- Otherwise the equivalent T (``equivalent_turbidity``) = (τ_m + τ_h)/τ_m, Preetham, Shirley &
  Smits 1999's definition of turbidity. The two routes differ: earth-preetham's aerosol has T = 3,
  its columns an equivalent T of 2.75 (its molecular column, 0.108 at 550 nm, is thicker than the
  0.0971 that the turbidity aerosol's β(T) matches with its 1.2 km scale height).

``turbidity`` gives T with the route it took. Whether a model covers that T (its range, an
Earth-like molecular column, the observer's altitude) is the model's own check.
"""

from dataclasses import replace
from typing import Any

from skyref.atmosphere.aerosol import TurbidityAerosol
from skyref.atmosphere.optical_depth import optical_depth
from skyref.atmosphere.phase import RayleighPhase
from skyref.errors import InputError

WAVELENGTH_NM = 550.0
"""The wavelength (nm) at which the optical depths that define the turbidity are taken."""

# The source texts of ``turbidity``: T given by the atmosphere's turbidity aerosol, or its equivalent.
GIVEN = "its turbidity aerosol"
EQUIVALENT = "its equivalent (tau_m + tau_h)/tau_m at 550 nm"


def scatterers(atmosphere: Any) -> tuple[tuple, tuple]:
    """The (molecular, haze) constituents of an atmosphere.

    Molecular: those with a Rayleigh phase; haze: the other scattering ones (with a phase that is not
    Rayleigh).

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.

    Returns
    -------
    molecular, haze : tuple of Constituent
        The constituents of each kind.
    """
    molecular = tuple(c for c in atmosphere.constituents if isinstance(c.phase, RayleighPhase))
    haze = tuple(c for c in atmosphere.constituents
                 if c.phase is not None and not isinstance(c.phase, RayleighPhase))
    return molecular, haze


def vertical_depths_550(atmosphere: Any, altitude: float = 0.0) -> tuple[float, float]:
    """Vertical optical depths (τ_m, τ_h) at 550 nm of the molecular constituents and the haze.

    Vertical optical depths at 550 nm, from ``altitude`` (m) to the top of the atmosphere, of the molecular
    constituents and of the haze (``scatterers``), each their extinction (absorption included);
    absorption-only constituents (ozone) count in neither.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    altitude : float
        Base of the columns (m).

    Returns
    -------
    tau_m, tau_h : float
        Dimensionless.
    """
    def depth(constituents: tuple) -> float:
        if not constituents:
            return 0.0
        column = replace(atmosphere, constituents=constituents)
        # A vertical ray leaves the atmosphere within its thickness from any altitude >= 0.
        return float(optical_depth(column, [WAVELENGTH_NM], altitude, 1.0, atmosphere.thickness)[0])

    molecular, haze = scatterers(atmosphere)
    return depth(molecular), depth(haze)


def aerosol_turbidities(atmosphere: Any) -> tuple[float, ...]:
    """The distinct T of the atmosphere's haze constituents that are ``TurbidityAerosol``, sorted.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.

    Returns
    -------
    tuple of float
        T values, dimensionless.
    """
    return tuple(sorted({c.scattering.turbidity for c in scatterers(atmosphere)[1]
                         if isinstance(c.scattering, TurbidityAerosol)}))


def given_turbidity(atmosphere: Any) -> float | None:
    """The T of the atmosphere's turbidity aerosol(s) when they are its only haze and have one distinct T.

    Otherwise None (no turbidity aerosol, other haze too, or several T).

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.

    Returns
    -------
    float or None
        T, dimensionless.
    """
    haze = scatterers(atmosphere)[1]
    turbidities = aerosol_turbidities(atmosphere)
    if len(turbidities) == 1 and all(isinstance(c.scattering, TurbidityAerosol) for c in haze):
        return float(turbidities[0])
    return None


def equivalent_turbidity(atmosphere: Any, altitude: float = 0.0) -> float:
    """Turbidity T = (τ_m + τ_h)/τ_m at 550 nm (Preetham et al. 1999's definition).

    Of the columns above ``altitude``, see ``vertical_depths_550``.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    altitude : float
        Altitude of the columns' base (m).

    Returns
    -------
    float
        T, dimensionless, ≥ 1.

    Raises
    ------
    InputError
        If the atmosphere has no molecular scattering there.
    """
    molecular, haze = vertical_depths_550(atmosphere, altitude)
    if molecular <= 0.0:
        raise InputError("atmosphere", getattr(atmosphere, "name", atmosphere), "has no Rayleigh constituent")
    return (molecular + haze) / molecular


def turbidity(atmosphere: Any, altitude: float = 0.0) -> tuple[float, str]:
    """The atmosphere's turbidity T and where it comes from.

    ``given_turbidity`` if the atmosphere has one (source ``GIVEN``), otherwise ``equivalent_turbidity`` of
    the columns above ``altitude`` (m) (source ``EQUIVALENT``).

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.
    altitude : float
        Base of the columns (m), for the equivalent turbidity.

    Returns
    -------
    T : float
        Dimensionless.
    source : str
        ``GIVEN`` or ``EQUIVALENT``.

    Raises
    ------
    InputError
        If T must be computed and the atmosphere has no molecular scattering.
    """
    given = given_turbidity(atmosphere)
    if given is not None:
        return given, GIVEN
    return equivalent_turbidity(atmosphere, altitude), EQUIVALENT
