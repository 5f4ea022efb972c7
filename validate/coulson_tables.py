"""Published polarised radiances of a Rayleigh layer: the corrected Coulson, Dave & Sekera tables.

Coulson, Dave & Sekera (1960, *Tables Related to Radiation Emerging from a Planetary Atmosphere with
Rayleigh Scattering*) as corrected by Natraj, Li & Yung (2009, ApJ 691, 1909): a homogeneous layer of
Rayleigh scatterers without depolarisation, optical depth ``TAU`` = 0.5, single-scattering albedo 1,
lit by a collimated unpolarised beam with cos zenith ``MU_SUN`` = 0.2 and incident flux π per unit area
normal to it, over a Lambertian ground.

- ``TABLES``: the Stokes vector reflected at the top over a ground of albedo 0 or 0.8, per view (μ, φ),
  the values quoted in sasktran2's tests (its legacy vector discrete-ordinates tests "Coulsen Albedo 0"
  and "0.8", and its Coulson example);
- ``TRANSMITTED``: the diffuse Stokes vector reaching the black ground (albedo 0), a subset of the grid
  of Natraj, Li & Yung's Tables 2, 4 and 6 (I, Q, U at the bottom; p. 1912–1913).

The tables of albedo 0.25 and of the ground under albedo 0.8 are in the authors' data files
(web.gps.caltech.edu/~vijay/Rayleigh_Scattering_Tables), not reachable here.

As published, their Q is I_r − I_l (r perpendicular to the meridian plane), the negative of skyref's
Q = I(e₁) − I(e₂) with e₁ in the meridian plane (``skyref.atmosphere.stokes``; the reference vector's
side does not matter), their U is skyref's, and φ is the view's azimuth minus the sun's, counter-
clockwise seen from above (``validate.plane_parallel_vector`` reproduces both tables to 1e-5 that way).
"""

import numpy as np

#: Optical depth of the layer.
TAU = 0.5
#: Cosine of the beam's zenith angle.
MU_SUN = 0.2
#: Ground albedo → rows (μ of the reflected light, φ in degrees, I, Q, U) as published (incident flux π).
TABLES = {
    0.0: [(0.02, 0, 0.44129802, -0.01753141, 0.0), (0.4, 0, 0.16889020, 0.01119511, 0.0),
          (1.0, 0, 0.05300496, 0.03755859, 0.0), (0.02, 60, 0.30091208, -0.15965601, 0.07365528),
          (0.4, 60, 0.12752450, -0.06066038, 0.05293867), (1.0, 60, 0.05300496, -0.01877930, 0.03252669),
          (0.02, 30, 0.39444956, -0.06485313, 0.04390364), (0.92, 60, 0.05643322, -0.01979730, 0.03822653)],
    0.8: [(0.02, 0, 0.47382125, -0.01553672, 0.0), (0.4, 0, 0.23059806, 0.01144320, 0.0),
          (1.0, 0, 0.13280858, 0.03755859, 0.0), (0.02, 60, 0.33343531, -0.15766132, 0.07365528),
          (0.4, 60, 0.18923236, -0.06041229, 0.05293867), (1.0, 60, 0.13280858, -0.01877930, 0.03252669)],
}

#: Rows (μ of the transmitted light, φ in degrees, I, Q, U) of the diffuse light at the black ground, as
#: published (incident flux π; Natraj, Li & Yung 2009, Tables 2, 4, 6).
TRANSMITTED = [(0.02, 0, 0.09703171, -0.00920833, 0.0), (0.02, 60, 0.07295573, -0.03301054, 0.01213073),
               (0.4, 0, 0.14070011, -0.01160882, 0.0), (0.4, 60, 0.10365367, -0.05246997, 0.00073690),
               (0.4, 120, 0.09500316, -0.04381947, 0.03672088), (0.4, 180, 0.12339910, 0.00569219, 0.0),
               (0.64, 0, 0.10305234, 0.00169861, 0.0), (0.64, 60, 0.07949285, -0.03851183, -0.01074985),
               (0.64, 120, 0.07002363, -0.02904261, 0.03637667), (0.64, 180, 0.08411390, 0.02063705, 0.0),
               (0.84, 0, 0.07348081, 0.01547851, 0.0), (0.84, 60, 0.06174753, -0.02712704, -0.01865230),
               (0.84, 120, 0.05427833, -0.01965783, 0.03405355), (0.84, 180, 0.05854240, 0.03041692, 0.0),
               (1.0, 0, 0.04682203, 0.03225729, 0.0), (1.0, 60, 0.04682203, -0.01612864, -0.02793563)]


def in_skyref_units(rows: list[tuple]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Published rows in skyref's conventions (module docstring).

    Parameters
    ----------
    rows : list of tuple
        (μ, φ in degrees, I, Q, U) as published.

    Returns
    -------
    tuple of numpy.ndarray
        (μ, shape (N,); φ, the view's azimuth minus the sun's (rad), shape (N,); (I, Q, U) per unit beam
        irradiance (sr⁻¹), skyref's Q, shape (N, 3)).
    """
    rows = np.array(rows)
    return rows[:, 0], np.radians(rows[:, 1]), rows[:, 2:] * np.array([1.0, -1.0, 1.0]) / np.pi


def reflected_stokes(albedo: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The published views and Stokes vectors of one ground albedo in skyref's conventions.

    Parameters
    ----------
    albedo : float
        A key of ``TABLES``: 0.0 or 0.8.

    Returns
    -------
    tuple of numpy.ndarray
        (μ of the reflected light, shape (N,); φ, the view's azimuth minus the sun's (rad), shape (N,);
        (I, Q, U) per unit beam irradiance (sr⁻¹), skyref's Q, shape (N, 3)).
    """
    return in_skyref_units(TABLES[albedo])


def transmitted_stokes() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The published diffuse light at the black ground (``TRANSMITTED``) in skyref's conventions.

    Returns
    -------
    tuple of numpy.ndarray
        As ``in_skyref_units``: μ of the view up, φ (rad), (I, Q, U) (sr⁻¹ per unit beam irradiance).
    """
    return in_skyref_units(TRANSMITTED)
