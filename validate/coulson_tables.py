"""Published polarised radiances of a Rayleigh layer: the corrected Coulson, Dave & Sekera tables.

Coulson, Dave & Sekera (1960, *Tables Related to Radiation Emerging from a Planetary Atmosphere with
Rayleigh Scattering*) as corrected by Natraj, Li & Yung (2009, ApJ 691, 1909), the values quoted in
sasktran2's tests (its legacy vector discrete-ordinates tests "Coulsen Albedo 0" and "0.8", and its
Coulson example): a homogeneous layer of Rayleigh scatterers without depolarisation, optical depth
``TAU`` = 0.5, single-scattering albedo 1, lit by a collimated unpolarised beam with cos zenith
``MU_SUN`` = 0.2 and incident flux π per unit area normal to it, over a Lambertian ground of albedo 0
or 0.8; the Stokes vector reflected at the top, per view (μ, φ).

As quoted, their Q is I_r − I_l (r perpendicular to the meridian plane), the negative of skyref's
Q = I(e₁) − I(e₂) with e₁ in the meridian plane (``skyref.atmosphere.stokes``; the reference vector's
side does not matter), their U is skyref's, and φ is the view's azimuth minus the sun's, counter-
clockwise seen from above (``validate.plane_parallel_vector`` reproduces them to 5e-6 that way).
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
    rows = np.array(TABLES[albedo])
    return rows[:, 0], np.radians(rows[:, 1]), rows[:, 2:] * np.array([1.0, -1.0, 1.0]) / np.pi
