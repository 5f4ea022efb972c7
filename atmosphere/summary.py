"""A plain-text table of an atmosphere's key numbers, for ``skyref presets``."""

import numpy as np

from skyref.atmosphere.atmosphere import Atmosphere, Constituent
from skyref.atmosphere.optical_depth import optical_depth
from skyref.atmosphere.spectrum import RGB_WAVELENGTHS


def _profile_text(constituent: Constituent) -> str:
    """Short text of a constituent's density profile (type and its main lengths in km)."""
    d = constituent.density.to_dict()
    if d["type"] == "exponential":
        return f"exp H={d['scale_height'] / 1e3:g} km"
    if d["type"] == "layers":
        return "layers " + "-".join(f"{a / 1e3:g}" for a in d["altitudes"]) + " km"
    return d["type"]


def _phase_text(constituent: Constituent) -> str:
    """Short text of a constituent's phase function (type and its float parameters), "-" if none."""
    if constituent.phase is None:
        return "-"
    d = constituent.phase.to_dict()
    extras = " ".join(f"{k}={v:g}" for k, v in d.items() if isinstance(v, float))
    return f"{d['type']} {extras}".strip()


def _micro(values: np.ndarray) -> str:
    """Coefficients (m⁻¹) as text in units of 1e-6 m⁻¹."""
    return " ".join(f"{v * 1e6:7.3f}" for v in values)


def atmosphere_table(atmosphere: Atmosphere) -> str:
    """Plain-text table of an atmosphere's key numbers.

    Radii, albedo, and per constituent its profile, sea-level βsc and βab at the
    rgb wavelengths (680/550/440 nm, in 1e-6 m⁻¹) and phase; then the vertical
    optical depth from the ground to the top.

    Parameters
    ----------
    atmosphere : Atmosphere
        The atmosphere.

    Returns
    -------
    str
        The table, one line per row, joined by newlines.
    """
    wavelengths = np.array(RGB_WAVELENGTHS)
    lines = [f"{atmosphere.name}: {atmosphere.description}",
             f"  ground radius {atmosphere.ground_radius / 1e3:g} km, top {atmosphere.top_radius / 1e3:g} km, "
             f"ground albedo {atmosphere.ground_albedo:g}",
             f"  {'constituent':<11} {'profile':<22} {'βsc 680/550/440 (1e-6/m)':<25} "
             f"{'βab 680/550/440 (1e-6/m)':<25} phase"]
    for c in atmosphere.constituents:
        lines.append(f"  {c.name:<11} {_profile_text(c):<22} {_micro(c.scattering(wavelengths)):<25} "
                     f"{_micro(c.absorption(wavelengths)):<25} {_phase_text(c)}")
    tau = optical_depth(atmosphere, wavelengths, 0.0, 1.0, atmosphere.thickness)
    lines.append("  vertical optical depth 680/550/440: " + " ".join(f"{t:.4f}" for t in np.ravel(tau)))
    return "\n".join(lines)
