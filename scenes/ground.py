"""The planet's ground as a triangle mesh in the observer-local frame.

Mitsuba's float32 sphere at planetary radius is wrong near the observer (12 %
distance error and false hits at 2 m), so the ground is a
closed polar grid around the observer's nadir whose vertices are computed in
float64 and stored relative to the observer, where float32 is fine-grained
(mm near the observer). Vertex (s, φ) at arc distance s from the nadir:

    (R sin(s/R) cos φ, R sin(s/R) sin φ, −h_obs − 2R sin²(s/2R)),

free of the cancellation in R cos(s/R) − (R + h_obs). Rings are spaced by a
fraction of their distance near the observer, then evenly to the antipode; the
flat triangles lie at most Δs²/(8R) below the sphere (``max_sag``). Vertex normals
are the exact sphere normals, so shading sees a smooth sphere.
"""

import math

import numpy as np

#: Ring spacing: growth factor near the observer, the largest spacing (m), and at most
#: ``MAX_EVEN_RINGS`` evenly spaced rings (so that huge test planets stay small meshes).
RING_GROWTH = 0.08
MAX_RING_SPACING = 40e3
MAX_EVEN_RINGS = 1000
#: Arc distance (m) of the first ring from the nadir, where the geometric spacing starts.
FIRST_RING = 1.0
#: Azimuth steps of every ring.
AZIMUTH_SEGMENTS = 512


def ring_distances(ground_radius: float) -> np.ndarray:
    """Arc distances of the rings from the nadir.

    0, then geometric to ``MAX_RING_SPACING`` steps, then even steps to the antipode πR.

    Parameters
    ----------
    ground_radius : float
        Radius R of the ground sphere (m).

    Returns
    -------
    numpy.ndarray
        Arc distances (m), increasing from 0 to πR, shape (rings,).
    """
    end = math.pi * ground_radius
    widest = even_spacing(ground_radius)
    rings = [0.0, FIRST_RING]
    while rings[-1] < end:
        rings.append(rings[-1] + min(RING_GROWTH * rings[-1], widest))
    rings[-1] = end
    return np.array(rings)


def even_spacing(ground_radius: float) -> float:
    """Spacing of the evenly spaced far rings.

    Parameters
    ----------
    ground_radius : float
        Radius R of the ground sphere (m).

    Returns
    -------
    float
        max(MAX_RING_SPACING, πR/MAX_EVEN_RINGS) (m).
    """
    return max(MAX_RING_SPACING, math.pi * ground_radius / MAX_EVEN_RINGS)


def max_sag(ground_radius: float) -> float:
    """Largest depth of a triangle below the sphere, from the widest ring or azimuth step: Δs²/(8R).

    Parameters
    ----------
    ground_radius : float
        Radius R of the ground sphere (m).

    Returns
    -------
    float
        The depth (m).
    """
    chord = max(even_spacing(ground_radius), 2 * ground_radius * math.sin(math.pi / AZIMUTH_SEGMENTS))
    return chord * chord / (8 * ground_radius)


def ground_mesh(ground_radius: float, observer_altitude: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The closed ground mesh, outward facing (counter-clockwise seen from above).

    Parameters
    ----------
    ground_radius : float
        Radius R of the ground sphere (m).
    observer_altitude : float
        The observer's altitude above the ground (m).

    Returns
    -------
    tuple of numpy.ndarray
        Vertices (m, observer frame), float64, shape (n, 3); unit sphere normals, shape (n, 3);
        faces, uint32, shape (m, 3).
    """
    s = ring_distances(ground_radius)[1:-1]          # interior rings; the nadir and antipode are single vertices
    phi = np.linspace(0.0, 2 * math.pi, AZIMUTH_SEGMENTS, endpoint=False)
    angle = s / ground_radius
    ring_radius = ground_radius * np.sin(angle)
    depth = observer_altitude + 2 * ground_radius * np.sin(angle / 2) ** 2
    rings = np.stack([np.outer(ring_radius, np.cos(phi)), np.outer(ring_radius, np.sin(phi)),
                      np.repeat(-depth[:, None], AZIMUTH_SEGMENTS, axis=1)], axis=-1).reshape(-1, 3)
    nadir = [0.0, 0.0, -observer_altitude]
    antipode = [0.0, 0.0, -observer_altitude - 2 * ground_radius]
    vertices = np.vstack([nadir, rings, antipode])
    centre = np.array([0.0, 0.0, -(ground_radius + observer_altitude)])
    normals = vertices - centre
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return vertices, normals, _faces(len(s), AZIMUTH_SEGMENTS)


def _faces(n_rings: int, n_azimuth: int) -> np.ndarray:
    """Triangles of the polar grid.

    A fan at the nadir (vertex 0), quads between rings, a fan at the antipode (last vertex);
    ring k, azimuth j is vertex 1 + k·n_azimuth + j.
    """
    j = np.arange(n_azimuth)
    nxt = (j + 1) % n_azimuth
    fans_top = np.stack([np.zeros(n_azimuth, int), 1 + j, 1 + nxt], axis=1)
    k = np.arange(n_rings - 1)[:, None]
    a, b = 1 + k * n_azimuth + j, 1 + k * n_azimuth + nxt          # inner ring
    c, d = a + n_azimuth, b + n_azimuth                            # outer ring
    quads = np.concatenate([np.stack([a, c, d], -1).reshape(-1, 3), np.stack([a, d, b], -1).reshape(-1, 3)])
    last = 1 + (n_rings - 1) * n_azimuth
    antipode = 1 + n_rings * n_azimuth
    fans_bottom = np.stack([last + j, np.full(n_azimuth, antipode), last + nxt], axis=1)
    return np.concatenate([fans_top, quads, fans_bottom]).astype(np.uint32)
