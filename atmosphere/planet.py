"""Planet geometry: altitudes, directions and sphere crossings along rays.

The planet is a sphere of ground radius R_g (m) with a concentric atmosphere up
to the top radius R_t (m). A ray starts at altitude h0 (m above the ground) with
μ = cos of its zenith angle there (+1 straight up, 0 horizontal, −1 straight
down) and runs for a distance t ≥ 0 (m). Its radius is

    r(t) = sqrt(r0² + 2 r0 μ t + t²),  r0 = R_g + h0.

Planet-scale numerics (DESIGN.md, "Numerics: traps"): a radius near 6.4e6 m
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

The kernels ``radius_after``, ``rise_after``, ``cosine_after`` (of r0 = R_g + h0), ``line_crossings``,
``ground_hit`` and ``air_segment`` skip the input checks of the public functions built on them;
``optical_depth`` and the sky models call them inside their quadrature loops, on inputs they checked.
"""

import numpy as np

from skyref.errors import InputError, positive


def _require(field: str, value: np.ndarray, ok: np.ndarray, reason: str) -> None:
    if not np.all(ok):
        raise InputError(field, float(value[~ok].flat[0]), reason)


def _finite(field: str, value) -> np.ndarray:
    try:
        x = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(field, value, "must be a number or an array of numbers") from None
    _require(field, x, np.isfinite(x), "must be finite")
    return x


def checked_altitude(field: str, value) -> np.ndarray:
    """``value`` as a float64 array of altitudes (m), finite and ≥ 0, else InputError."""
    x = _finite(field, value)
    _require(field, x, x >= 0, "must be >= 0 m")
    return x


def checked_cosine(field: str, value) -> np.ndarray:
    """``value`` as a float64 array of direction cosines in [−1, 1], else InputError."""
    x = _finite(field, value)
    _require(field, x, np.abs(x) <= 1, "must lie in [-1, 1]")
    return x


def checked_distance(field: str, value) -> np.ndarray:
    """``value`` as a float64 array of distances along a ray (m), finite and ≥ 0, else InputError."""
    x = _finite(field, value)
    _require(field, x, x >= 0, "must be >= 0 m")
    return x


def _top_altitude(ground_radius: float, top_radius) -> float:
    """Altitude of the top of the atmosphere, R_t − R_g (m)."""
    if not positive("top_radius", top_radius) > ground_radius:
        raise InputError("top_radius", top_radius, f"must exceed ground_radius ({ground_radius})")
    return float(top_radius) - ground_radius


def radius_after(r0: np.ndarray, mu: np.ndarray, t: np.ndarray) -> np.ndarray:
    """r(t) = sqrt((r0 μ + t)² + r0² (1 − μ)(1 + μ)) (m): a sum of squares, free of cancellation."""
    return np.hypot(r0 * mu + t, r0 * np.sqrt((1 - mu) * (1 + mu)))


def rise_after(r0: np.ndarray, mu: np.ndarray, t: np.ndarray) -> np.ndarray:
    """h(t) − h0 = (2 r0 μ t + t²)/(r(t) + r0) (m), i.e. (r² − r0²)/(r + r0) without subtracting radii."""
    return t * (2 * r0 * mu + t) / (radius_after(r0, mu, t) + r0)


def cosine_after(r0: np.ndarray, mu: np.ndarray, t: np.ndarray) -> np.ndarray:
    """μ(t) = (r0 μ + t)/r(t): cos of the zenith angle at the point reached."""
    return (r0 * mu + t) / radius_after(r0, mu, t)


def line_crossings(h0: np.ndarray, mu: np.ndarray, sphere_altitude, ground_radius: float):
    """Both roots t1 ≤ t2 (m, signed) of |o + t d| = R_g + h_s, NaN where the line misses.

    t² + 2 b t + c = 0 with b = r0 μ and c = (h0 − h_s)(r0 + r_s); Δ = b² − c;
    q = −(b + sign(b) √Δ); the roots are q and c/q (no cancellation in either).
    """
    r0 = ground_radius + h0
    b = r0 * mu
    c = (h0 - sphere_altitude) * (r0 + ground_radius + sphere_altitude)
    disc = b * b - c
    q = -(b + np.copysign(np.sqrt(np.where(disc >= 0, disc, np.nan)), b))
    other = np.where(q != 0, c / np.where(q != 0, q, 1.0), 0.0) + 0.0  # q = 0: double root t = 0; + 0.0 turns −0 into 0
    return np.minimum(q, other), np.maximum(q, other)


def ground_hit(h0: np.ndarray, mu: np.ndarray, ground_radius: float) -> np.ndarray:
    """Distance (m) to the first ground hit, inf where the ray misses: ``ground_distance`` without
    its input checks."""
    near, _ = line_crossings(h0, mu, 0.0, ground_radius)
    return np.where(near >= 0, near, np.inf)


def air_segment(h0: np.ndarray, mu: np.ndarray, ground_radius: float, top_altitude: float):
    """(t_enter, t_exit) (m) of the ray inside the atmosphere (top at ``top_altitude`` m) before the
    ground: ``atmosphere_segment`` without its input checks."""
    near, far = line_crossings(h0, mu, top_altitude, ground_radius)
    inside = h0 < top_altitude
    reaches = inside | (far >= 0)
    enter = np.where(inside, 0.0, np.where(reaches, np.maximum(near, 0.0), np.inf))
    leave = np.where(reaches, np.minimum(far, ground_hit(h0, mu, ground_radius)), np.inf)
    return enter, leave


def altitude_along_ray(h0, mu, t, ground_radius: float) -> np.ndarray:
    """Altitude h(t) (m) reached after a distance t (m) along the ray (h0 m, μ).

    h(t) = h0 + (2 r0 μ t + t²)/(r(t) + r0), accurate to ~1e-16·t, not to the
    1e-9 m rounding of r(t) − R_g.
    """
    h0, mu, t = checked_altitude("h0", h0), checked_cosine("mu", mu), checked_distance("t", t)
    radius = positive("ground_radius", ground_radius)
    return h0 + rise_after(radius + h0, mu, t)


def mu_along_ray(h0, mu, t, ground_radius: float) -> np.ndarray:
    """Cos of the zenith angle at the point reached after t (m): μ(t) = (r0 μ + t)/r(t)."""
    h0, mu, t = checked_altitude("h0", h0), checked_cosine("mu", mu), checked_distance("t", t)
    return cosine_after(positive("ground_radius", ground_radius) + h0, mu, t)


def altitude_of_point(p, observer_altitude, ground_radius: float) -> np.ndarray:
    """Altitude (m) of points ``p`` (m, shape (..., 3)) given in the observer-local frame.

    The observer is at the origin, +Z is its zenith and the planet centre is
    c = (0, 0, −r_o), r_o = R_g + h_obs (DESIGN.md, "float32 at planetary scale"):
    h = h_obs + (|p|² + 2 r_o p_z)/(|p − c| + r_o).
    """
    p = _finite("p", p)
    if p.shape[-1:] != (3,):
        raise InputError("p", p.shape, "must have shape (..., 3)")
    h_obs = checked_altitude("observer_altitude", observer_altitude)
    r_obs = positive("ground_radius", ground_radius) + h_obs
    x, y, z = np.moveaxis(p, -1, 0)
    distance_to_centre = np.sqrt(x * x + y * y + (z + r_obs) ** 2)
    return h_obs + (x * x + y * y + z * z + 2 * r_obs * z) / (distance_to_centre + r_obs)


def sphere_distances(h0, mu, sphere_altitude, ground_radius: float):
    """Distances (t_near, t_far) (m) where the ray meets the sphere of radius R_g + h_s.

    Only crossings at t ≥ 0 count; a crossing behind the start is NaN, so an
    observer inside the sphere gets (NaN, exit) and a ray that misses it gets
    (NaN, NaN). A tangent ray gets t_near = t_far.
    """
    h0, mu = checked_altitude("h0", h0), checked_cosine("mu", mu)
    radius = positive("ground_radius", ground_radius)
    sphere_altitude = _finite("sphere_altitude", sphere_altitude)
    _require("sphere_altitude", sphere_altitude, sphere_altitude > -radius, "must be above the planet centre")
    near, far = line_crossings(h0, mu, sphere_altitude, radius)
    return np.where(near >= 0, near, np.nan), np.where(far >= 0, far, np.nan)


def ground_distance(h0, mu, ground_radius: float) -> np.ndarray:
    """Distance (m) to the first ground hit, inf where the ray misses the ground.

    A ray that starts on the ground (h0 = 0) hits it at t = 0 when μ ≤ 0 and
    misses it when μ > 0.
    """
    h0, mu = checked_altitude("h0", h0), checked_cosine("mu", mu)
    return ground_hit(h0, mu, positive("ground_radius", ground_radius))


def top_distance(h0, mu, ground_radius: float, top_radius: float) -> np.ndarray:
    """Distance (m) to the first crossing of the top of the atmosphere (radius R_t) at t ≥ 0,
    ignoring the ground: the exit for an observer inside, the entry for one in space;
    inf where the ray never meets that sphere."""
    h0, mu = checked_altitude("h0", h0), checked_cosine("mu", mu)
    radius = positive("ground_radius", ground_radius)
    near, far = line_crossings(h0, mu, _top_altitude(radius, top_radius), radius)
    return np.where(near >= 0, near, np.where(far >= 0, far, np.inf))


def horizon_dip(h0, ground_radius: float) -> np.ndarray:
    """Geometric dip (rad) of the horizon below the horizontal seen from altitude h0 (m).

    arccos(R_g/r0) = atan2(sqrt(h0 (2 R_g + h0)), R_g), stable down to h0 → 0.
    A ray hits the ground iff it points further down: μ < −sin(dip).
    """
    h0 = checked_altitude("h0", h0)
    radius = positive("ground_radius", ground_radius)
    return np.arctan2(np.sqrt(h0 * (2 * radius + h0)), radius)


def atmosphere_segment(h0, mu, ground_radius: float, top_radius: float):
    """The part [t_enter, t_exit] (m) of the ray inside the atmosphere before it hits the ground.

    Inside the atmosphere (h0 < R_t − R_g) t_enter = 0 and t_exit is the ground
    hit or the exit through the top, whichever comes first. From space (h0 ≥
    R_t − R_g) t_enter is the entry through the top; a ray that never enters
    gets t_enter = t_exit = inf. The segment has length t_exit − t_enter ≥ 0
    (0 for a tangent ray, or a ray leaving the top upwards from exactly on it).
    """
    h0, mu = checked_altitude("h0", h0), checked_cosine("mu", mu)
    radius = positive("ground_radius", ground_radius)
    return air_segment(h0, mu, radius, _top_altitude(radius, top_radius))
