"""Mitsuba 3 plugins of skyref and their registration.

The plugins: the spherical atmosphere medium, the mixture phase function, the sky
sensors, the fast atmosphere integrator and the meridian-frame Stokes wrapper of a stock
integrator (``plugins.stokes``).

``use_mode("rgb")`` (or ``"spectral"``) checks Dr.Jit's LLVM, selects the llvm
variant of the mode and registers every plugin for it; ``use_mode(mode, "cuda")``
selects the CUDA variant instead (a CUDA GPU and driver needed; CPU llvm is the
default and what the tests run). ``polarized=True`` selects Mitsuba's polarised
variant of the mode, for a polarised Case rendered by a stock integrator (the fast
integrator carries its own Mueller products in the ordinary variants); the wheel has
one for the spectral mode only.
"""

from skyref.errors import InputError

VARIANTS = {"rgb": "llvm_ad_rgb", "spectral": "llvm_ad_spectral"}
DEVICES = ("llvm", "cuda")


def variant_of(mode: str, device: str = "llvm", polarized: bool = False) -> str:
    """The Mitsuba variant of a mode on a device.

    Parameters
    ----------
    mode : str
        "rgb" or "spectral" (a key of ``VARIANTS``).
    device : str
        "llvm" (the CPU) or "cuda" (an NVIDIA GPU).
    polarized : bool
        Mitsuba's polarised variant of the mode (spectral only).

    Returns
    -------
    str
        The variant's name, e.g. "llvm_ad_rgb", "cuda_ad_spectral" or "llvm_ad_spectral_polarized".

    Raises
    ------
    InputError
        If ``device`` is not one of ``DEVICES``, or a polarised variant is asked for the rgb mode.
    """
    if device not in DEVICES:
        raise InputError("device", device, f"must be one of {', '.join(DEVICES)}")
    if polarized and mode != "spectral":
        raise InputError("mode", mode, "a polarised Case with a stock integrator needs --mode spectral "
                                       "(Mitsuba has no rgb polarised variant)")
    return VARIANTS[mode].replace("llvm", device, 1) + ("_polarized" if polarized else "")


def use_mode(mode: str, device: str = "llvm", polarized: bool = False) -> None:
    """Select the Mitsuba variant of ``mode`` on ``device`` and register skyref's plugins for it.

    Parameters
    ----------
    mode : str
        "rgb" or "spectral".
    device : str
        "llvm" (the CPU, default: its LLVM is checked first) or "cuda" (an NVIDIA GPU).
    polarized : bool
        Select Mitsuba's polarised variant (``variant_of``; spectral only).

    Raises
    ------
    InputError
        If ``device`` is unknown, or its CUDA variant is unavailable (no GPU, no driver, or a
        Mitsuba wheel without CUDA variants), or a polarised variant is asked for the rgb mode.
    LLVMError
        If Dr.Jit's LLVM backend is missing or too old (llvm only; ``plugins.llvm``).
    """
    variant = variant_of(mode, device, polarized)
    if device == "llvm":
        from skyref.plugins.llvm import require_llvm

        require_llvm()
    import mitsuba as mi

    from skyref.plugins.fast import register_fast
    from skyref.plugins.medium import register_medium
    from skyref.plugins.phase import register_phase
    from skyref.plugins.sensors import register_sensors
    from skyref.plugins.stokes import register_stokes

    try:
        mi.set_variant(variant)
    except Exception as error:  # CUDA: no GPU, no driver, or a wheel without CUDA variants
        if device != "cuda":
            raise
        raise InputError("device", device, f"the CUDA variant {variant} is unavailable ({error})") from None
    register_sensors()
    register_medium()
    register_phase()
    register_fast()
    register_stokes()
