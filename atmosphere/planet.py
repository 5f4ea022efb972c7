"""Planet geometry: altitudes, directions and sphere crossings along rays.

The planet is a sphere of ground radius R_g (m) with a concentric atmosphere up
to the top radius R_t (m). A ray starts at altitude h0 (m above the ground) with
μ = cos of its zenith angle there (+1 straight up, 0 horizontal, −1 straight
down) and runs for a distance t ≥ 0 (m). Its radius is

    r(t) = sqrt(r0² + 2 r0 μ t + t²),  r0 = R_g + h0.

Planet-scale numerics: a radius near 6.4e6 m
carries an absolute rounding error of ~1e-9 m in float64 (0.5 m in float32), so
nothing here subtracts two radii. Altitudes come from differences that are small
themselves, h(t) = h0 + (2 r0 μ t + t²)/(r(t) + r0), and sphere crossings from
c = r0² − r_s² = (h0 − h_s)(r0 + r_s) with the stable quadratic formula
(Press et al., Numerical Recipes, 3rd ed., §5.6).

Conventions: arguments are float64 and broadcast against each other. Missing
crossings are NaN in ``sphere_distances`` (one value per crossing) and inf in
``ground_distance``, ``top_distance`` and ``atmosphere_segment`` ("never", so
that ``np.minimum`` composes them). Start altitudes must be ≥ 0: a point found
on the ground (which may round to −1e-10 m) is passed on with h0 = 0.

The kernels ``radius_after``, ``rise_after``, ``cosine_after``, ``distance_to_rise``,
``line_crossings``, ``ground_hit``, ``air_segment`` and ``point_altitude`` take an array namespace
``xp`` first (``skyref.atmosphere.arrays``) and are written once for numpy and Dr.Jit: the numpy
optical depth and the sky models call them with ``NUMPY`` inside their quadrature loops, the
Mitsuba medium and the fast integrator with ``drjit_namespace()`` in float64. They skip the input
checks of the public numpy functions built on them, which check every argument (``InputError``).
"""

import math

import numpy as np

from skyref.atmosphere.arrays import NUMPY
from skyref.errors import InputError, positive


def _require(field: str, value: np.ndarray, ok: np.ndarray, reason: str) -> None:
    """InputError naming ``field`` and its first value that is not ``ok``."""
    if not np.all(ok):
        raise InputError(field, float(value[~ok].flat[0]), reason)


def _finite(field: str, value) -> np.ndarray:
    """``value`` as a finite float64 array, else InputError naming ``field``."""
    try:
        x = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(field, value, "must be a number or an array of numbers") from None
    _require(field, x, np.isfinite(x), "must be finite")
    return x


def checked_altitude(field: str, value) -> np.ndarray:
    """The input as a float64 array of altitudes (m), finite and ≥ 0.

    Parameters
    ----------
    field : str
        The input's name, for the error.
    value : array_like
        The input.

    Returns
    -------
    numpy.ndarray
        ``value`` as float64.

    Raises
    ------
    InputError
        If a value is not a number, not finite or out of range, naming ``field``.
    """
    x = _finite(field, value)
    _require(field, x, x >= 0, "must be >= 0 m")
    return x


def checked_cosine(field: str, value) -> np.ndarray:
    """The input as a float64 array of direction cosines, finite and in [−1, 1].

    Parameters
    ----------
    field : str
        The input's name, for the error.
    value : array_like
        The input.

    Returns
    -------
    numpy.ndarray
        ``value`` as float64.

    Raises
    ------
    InputError
        If a value is not a number, not finite or out of range, naming ``field``.
    """
    x = _finite(field, value)
    _require(field, x, np.abs(x) <= 1, "must lie in [-1, 1]")
    return x


def checked_distance(field: str, value) -> np.ndarray:
    """The input as a float64 array of distances along a ray (m), finite and ≥ 0.

    Parameters
    ----------
    field : str
        The input's name, for the error.
    value : array_like
        The input.

    Returns
    -------
    numpy.ndarray
        ``value`` as float64.

    Raises
    ------
    InputError
        If a value is not a number, not finite or out of range, naming ``field``.
    """
    x = _finite(field, value)
    _require(field, x, x >= 0, "must be >= 0 m")
    return x


def _top_altitude(ground_radius: float, top_radius) -> float:
    """Altitude of the top of the atmosphere, R_t − R_g (m)."""
    if not positive("top_radius", top_radius) > ground_radius:
        raise InputError("top_radius", top_radius, f"must exceed ground_radius ({ground_radius})")
    return float(top_radius) - ground_radius


def radius_after(xp, r0, mu, t):
    """Radius r(t) (m) reached after a distance t along a ray from radius r0 with cos zenith μ.

    r(t) = hypot(r0 μ + t, r0 √((1 − μ)(1 + μ))): a sum of squares, free of cancellation.

    Parameters
    ----------
    xp : namespace
        Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
    r0 : array
        Radius of the start, R_g + h0 (m), an array of ``xp``.
    mu : array
        Cosine of the ray's zenith angle at the start, in [−1, 1].
    t : array
        Distance along the ray (m), ≥ 0.

    Returns
    -------
    array
        r(t) (m).
    """
    return xp.hypot(r0 * mu + t, r0 * xp.sqrt((1 - mu) * (1 + mu)))


def rise_after(xp, r0, mu, t):
    """Altitude gained, h(t) − h0 (m), after a distance t along a ray from radius r0 with cos zenith μ.

    h(t) − h0 = (2 r0 μ t + t²)/(r(t) + r0), i.e. (r² − r0²)/(r + r0) without subtracting radii.

    Parameters
    ----------
    xp : namespace
        Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
    r0 : array
        Radius of the start, R_g + h0 (m), an array of ``xp``.
    mu : array
        Cosine of the ray's zenith angle at the start, in [−1, 1].
    t : array
        Distance along the ray (m), ≥ 0.

    Returns
    -------
    array
        h(t) − h0 (m), negative where the ray descends.
    """
    return t * (2 * r0 * mu + t) / (radius_after(xp, r0, mu, t) + r0)


def cosine_after(xp, r0, mu, t):
    """Cosine of the zenith angle μ(t) = (r0 μ + t)/r(t) at the point reached after a distance t.

    Parameters
    ----------
    xp : namespace
        Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
    r0 : array
        Radius of the start, R_g + h0 (m), an array of ``xp``.
    mu : array
        Cosine of the ray's zenith angle at the start, in [−1, 1].
    t : array
        Distance along the ray (m), ≥ 0.

    Returns
    -------
    array
        μ(t), in [−1, 1].
    """
    return (r0 * mu + t) / radius_after(xp, r0, mu, t)


def distance_to_rise(xp, r0, mu, rise):
    """Distance s ≥ 0 (m) along a rising ray to gain the altitude ``rise``.

    The positive root of s² + 2 r0 μ s − a (2 r0 + a) = 0 (a = ``rise``), written as c/q with
    c = a (2 r0 + a) and q = r0 μ + √((r0 μ)² + c), free of cancellation; 0 where q = 0.

    Parameters
    ----------
    xp : namespace
        Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
    r0 : array
        Radius of the start, R_g + h0 (m).
    mu : array
        Cosine of the ray's zenith angle at the start, ≥ 0 (rising).
    rise : array
        Altitude to gain (m), ≥ 0.

    Returns
    -------
    array
        s (m).
    """
    c = rise * (2 * r0 + rise)
    q = r0 * mu + xp.sqrt((r0 * mu) ** 2 + c)
    return xp.where(q > 0, c / xp.where(q > 0, q, 1.0), 0.0)


def line_crossings(xp, h0, mu, sphere_altitude, ground_radius: float):
    """Both roots t1 ≤ t2 (m, signed) of |o + t d| = R_g + h_s, NaN where the line misses the sphere.

    t² + 2 b t + c = 0 with b = r0 μ and c = (h0 − h_s)(r0 + r_s); Δ = b² − c;
    q = −(b + sign(b) √Δ); the roots are q and c/q (no cancellation in either).

    Parameters
    ----------
    xp : namespace
        Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
    h0 : array
        Start altitude above the ground (m).
    mu : array
        Cosine of the ray's zenith angle at the start, in [−1, 1].
    sphere_altitude : float or array
        Altitude h_s of the sphere above the ground (m).
    ground_radius : float
        R_g (m).

    Returns
    -------
    tuple of array
        (t1, t2) (m): negative roots lie behind the start; NaN where Δ < 0.
    """
    r0 = ground_radius + h0
    b = r0 * mu
    c = (h0 - sphere_altitude) * (r0 + ground_radius + sphere_altitude)
    disc = b * b - c
    q = -(b + xp.copysign(xp.sqrt(xp.where(disc >= 0, disc, math.nan)), b))
    other = xp.where(q != 0, c / xp.where(q != 0, q, 1.0), 0.0) + 0.0  # q = 0: double root t = 0; + 0.0 turns −0 into 0
    return xp.minimum(q, other), xp.maximum(q, other)


def ground_hit(xp, h0, mu, ground_radius: float):
    """Distance (m) to the first ground hit at t ≥ 0, inf where the ray misses the ground.

    ``ground_distance`` without its input checks.

    Parameters
    ----------
    xp : namespace
        Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
    h0 : array
        Start altitude above the ground (m), ≥ 0.
    mu : array
        Cosine of the ray's zenith angle at the start, in [−1, 1].
    ground_radius : float
        R_g (m).

    Returns
    -------
    array
        Distance (m), inf where there is no hit.
    """
    near, _ = line_crossings(xp, h0, mu, 0.0, ground_radius)
    return xp.where(near >= 0, near, math.inf)


def air_segment(xp, h0, mu, ground_radius: float, top_altitude: float):
    """The part (t_enter, t_exit) (m) of a ray inside the atmosphere before the ground.

    ``atmosphere_segment`` without its input checks; the top of the atmosphere at ``top_altitude``.

    Parameters
    ----------
    xp : namespace
        Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
    h0 : array
        Start altitude above the ground (m), ≥ 0.
    mu : array
        Cosine of the ray's zenith angle at the start, in [−1, 1].
    ground_radius : float
        R_g (m).
    top_altitude : float
        R_t − R_g (m).

    Returns
    -------
    tuple of array
        (t_enter, t_exit) (m); both inf for a ray that never enters.
    """
    near, far = line_crossings(xp, h0, mu, top_altitude, ground_radius)
    inside = h0 < top_altitude
    reaches = inside | (far >= 0)
    enter = xp.where(inside, 0.0, xp.where(reaches, xp.maximum(near, 0.0), math.inf))
    leave = xp.where(reaches, xp.minimum(far, ground_hit(xp, h0, mu, ground_radius)), math.inf)
    return enter, leave


def point_altitude(xp, x, y, z, observer_altitude, ground_radius: float):
    """Altitude (m) of the point (x, y, z) of the observer-local frame.

    The observer is at the origin at altitude h_obs, +Z is its zenith and the planet centre is
    c = (0, 0, −r_o), r_o = R_g + h_obs. Subtracting |p − c| − R_g would lose the altitude to the
    rounding of radii (0.5 m in float32), so h = h_obs + (|p|² + 2 r_o z)/(|p − c| + r_o).

    Parameters
    ----------
    xp : namespace
        Array namespace (``skyref.atmosphere.arrays``): ``NUMPY`` or ``drjit_namespace()``.
    x, y, z : array
        The point's coordinates in the observer frame (m).
    observer_altitude : float or array
        h_obs (m), ≥ 0.
    ground_radius : float
        R_g (m).

    Returns
    -------
    array
        Altitude above the ground (m).
    """
    r_obs = ground_radius + observer_altitude
    distance_to_centre = xp.sqrt(x * x + y * y + (z + r_obs) * (z + r_obs))
    return observer_altitude + (x * x + y * y + z * z + 2 * r_obs * z) / (distance_to_centre + r_obs)


def altitude_along_ray(h0, mu, t, ground_radius: float) -> np.ndarray:
    """Altitude h(t) (m) reached after a distance t along a ray.

    h(t) = h0 + (2 r0 μ t + t²)/(r(t) + r0), accurate to ~1e-16·t, not to the
    1e-9 m rounding of r(t) − R_g.

    Parameters
    ----------
    h0 : array_like
        Start altitude above the ground (m), ≥ 0.
    mu : array_like
        Cosine of the ray's zenith angle at the start, in [−1, 1].
    t : array_like
        Distance along the ray (m), finite and ≥ 0.
    ground_radius : float
        R_g (m), > 0.

    Returns
    -------
    numpy.ndarray
        h(t) (m), the arguments broadcast.

    Raises
    ------
    InputError
        If an argument is out of range, naming it.
    """
    h0, mu, t = checked_altitude("h0", h0), checked_cosine("mu", mu), checked_distance("t", t)
    radius = positive("ground_radius", ground_radius)
    return h0 + rise_after(NUMPY, radius + h0, mu, t)


def mu_along_ray(h0, mu, t, ground_radius: float) -> np.ndarray:
    """Cosine of the zenith angle μ(t) = (r0 μ + t)/r(t) at the point reached after a distance t.

    Parameters
    ----------
    h0 : array_like
        Start altitude above the ground (m), ≥ 0.
    mu : array_like
        Cosine of the ray's zenith angle at the start, in [−1, 1].
    t : array_like
        Distance along the ray (m), finite and ≥ 0.
    ground_radius : float
        R_g (m), > 0.

    Returns
    -------
    numpy.ndarray
        μ(t), the arguments broadcast.

    Raises
    ------
    InputError
        If an argument is out of range, naming it.
    """
    h0, mu, t = checked_altitude("h0", h0), checked_cosine("mu", mu), checked_distance("t", t)
    return cosine_after(NUMPY, positive("ground_radius", ground_radius) + h0, mu, t)


def altitude_of_point(p, observer_altitude, ground_radius: float) -> np.ndarray:
    """Altitude (m) of points given in the observer-local frame (``point_altitude``).

    Parameters
    ----------
    p : array_like
        Points (m), shape (..., 3), the observer at the origin, +Z its zenith.
    observer_altitude : float or array_like
        h_obs (m), ≥ 0.
    ground_radius : float
        R_g (m), > 0.

    Returns
    -------
    numpy.ndarray
        Altitude (m), shape (...).

    Raises
    ------
    InputError
        If ``p`` is not finite or not of shape (..., 3), or an altitude is negative.
    """
    p = _finite("p", p)
    if p.shape[-1:] != (3,):
        raise InputError("p", p.shape, "must have shape (..., 3)")
    h_obs = checked_altitude("observer_altitude", observer_altitude)
    return point_altitude(NUMPY, *np.moveaxis(p, -1, 0), h_obs, positive("ground_radius", ground_radius))


def sphere_distances(h0, mu, sphere_altitude, ground_radius: float):
    """Distances (t_near, t_far) (m) where a ray meets the sphere of radius R_g + h_s.

    Only crossings at t ≥ 0 count; a crossing behind the start is NaN, so an
    observer inside the sphere gets (NaN, exit) and a ray that misses it gets
    (NaN, NaN). A tangent ray gets t_near = t_far.

    Parameters
    ----------
    h0 : array_like
        Start altitude above the ground (m), ≥ 0.
    mu : array_like
        Cosine of the ray's zenith angle at the start, in [−1, 1].
    sphere_altitude : float or array_like
        h_s (m), above the planet centre (h_s > −R_g).
    ground_radius : float
        R_g (m), > 0.

    Returns
    -------
    tuple of numpy.ndarray
        (t_near, t_far) (m), NaN where there is no crossing at t ≥ 0.

    Raises
    ------
    InputError
        If an argument is out of range, naming it.
    """
    h0, mu = checked_altitude("h0", h0), checked_cosine("mu", mu)
    radius = positive("ground_radius", ground_radius)
    sphere_altitude = _finite("sphere_altitude", sphere_altitude)
    _require("sphere_altitude", sphere_altitude, sphere_altitude > -radius, "must be above the planet centre")
    near, far = line_crossings(NUMPY, h0, mu, sphere_altitude, radius)
    return np.where(near >= 0, near, np.nan), np.where(far >= 0, far, np.nan)


def ground_distance(h0, mu, ground_radius: float) -> np.ndarray:
    """Distance (m) to the first ground hit, inf where the ray misses the ground.

    A ray that starts on the ground (h0 = 0) hits it at t = 0 when μ ≤ 0 and
    misses it when μ > 0.

    Parameters
    ----------
    h0 : array_like
        Start altitude above the ground (m), ≥ 0.
    mu : array_like
        Cosine of the ray's zenith angle at the start, in [−1, 1].
    ground_radius : float
        R_g (m), > 0.

    Returns
    -------
    numpy.ndarray
        Distance (m), inf where there is no hit.

    Raises
    ------
    InputError
        If an argument is out of range, naming it.
    """
    h0, mu = checked_altitude("h0", h0), checked_cosine("mu", mu)
    return ground_hit(NUMPY, h0, mu, positive("ground_radius", ground_radius))


def top_distance(h0, mu, ground_radius: float, top_radius: float) -> np.ndarray:
    """Distance (m) to the first crossing of the top of the atmosphere at t ≥ 0, ignoring the ground.

    The exit for an observer inside, the entry for one in space; inf where the ray never meets
    that sphere.

    Parameters
    ----------
    h0 : array_like
        Start altitude above the ground (m), ≥ 0.
    mu : array_like
        Cosine of the ray's zenith angle at the start, in [−1, 1].
    ground_radius : float
        R_g (m), > 0.
    top_radius : float
        R_t (m), > R_g.

    Returns
    -------
    numpy.ndarray
        Distance (m), inf where there is no crossing.

    Raises
    ------
    InputError
        If an argument is out of range, naming it.
    """
    h0, mu = checked_altitude("h0", h0), checked_cosine("mu", mu)
    radius = positive("ground_radius", ground_radius)
    near, far = line_crossings(NUMPY, h0, mu, _top_altitude(radius, top_radius), radius)
    return np.where(near >= 0, near, np.where(far >= 0, far, np.inf))


def horizon_dip(h0, ground_radius: float) -> np.ndarray:
    """Geometric dip (rad) of the horizon below the horizontal, seen from altitude h0.

    arccos(R_g/r0) = atan2(sqrt(h0 (2 R_g + h0)), R_g), stable down to h0 → 0.
    A ray hits the ground iff it points further down: μ < −sin(dip).

    Parameters
    ----------
    h0 : array_like
        Start altitude above the ground (m), ≥ 0.
    ground_radius : float
        R_g (m), > 0.

    Returns
    -------
    numpy.ndarray
        The dip (rad), ≥ 0.

    Raises
    ------
    InputError
        If an argument is out of range, naming it.
    """
    h0 = checked_altitude("h0", h0)
    radius = positive("ground_radius", ground_radius)
    return np.arctan2(np.sqrt(h0 * (2 * radius + h0)), radius)


def atmosphere_segment(h0, mu, ground_radius: float, top_radius: float):
    """The part [t_enter, t_exit] (m) of a ray inside the atmosphere before it hits the ground.

    Inside the atmosphere (h0 < R_t − R_g) t_enter = 0 and t_exit is the ground
    hit or the exit through the top, whichever comes first. From space (h0 ≥
    R_t − R_g) t_enter is the entry through the top; a ray that never enters
    gets t_enter = t_exit = inf. The segment has length t_exit − t_enter ≥ 0
    (0 for a tangent ray, or a ray leaving the top upwards from exactly on it).

    Parameters
    ----------
    h0 : array_like
        Start altitude above the ground (m), ≥ 0.
    mu : array_like
        Cosine of the ray's zenith angle at the start, in [−1, 1].
    ground_radius : float
        R_g (m), > 0.
    top_radius : float
        R_t (m), > R_g.

    Returns
    -------
    tuple of numpy.ndarray
        (t_enter, t_exit) (m).

    Raises
    ------
    InputError
        If an argument is out of range, naming it.
    """
    h0, mu = checked_altitude("h0", h0), checked_cosine("mu", mu)
    radius = positive("ground_radius", ground_radius)
    return air_segment(NUMPY, h0, mu, radius, _top_altitude(radius, top_radius))
