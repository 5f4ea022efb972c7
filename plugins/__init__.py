"""Mitsuba 3 plugins of skyref and their registration.

The plugins: the spherical atmosphere medium, the mixture phase function, the sky
sensors and the fast atmosphere integrator.

``use_mode("rgb")`` (or ``"spectral"``) checks Dr.Jit's LLVM, selects the llvm
variant of the mode and registers every plugin for it; ``use_mode(mode, "cuda")``
selects the CUDA variant instead (a CUDA GPU and driver needed; CPU llvm is the
default and what the tests run).
"""

from skyref.errors import InputError

VARIANTS = {"rgb": "llvm_ad_rgb", "spectral": "llvm_ad_spectral"}
DEVICES = ("llvm", "cuda")


def variant_of(mode: str, device: str = "llvm") -> str:
    """The Mitsuba variant of a mode on a device.

    Parameters
    ----------
    mode : str
        "rgb" or "spectral" (a key of ``VARIANTS``).
    device : str
        "llvm" (the CPU) or "cuda" (an NVIDIA GPU).

    Returns
    -------
    str
        The variant's name, e.g. "llvm_ad_rgb" or "cuda_ad_spectral".

    Raises
    ------
    InputError
        If ``device`` is not one of ``DEVICES``.
    """
    if device not in DEVICES:
        raise InputError("device", device, f"must be one of {', '.join(DEVICES)}")
    return VARIANTS[mode].replace("llvm", device, 1)


def use_mode(mode: str, device: str = "llvm") -> None:
    """Select the Mitsuba variant of ``mode`` on ``device`` and register skyref's plugins for it.

    Parameters
    ----------
    mode : str
        "rgb" or "spectral".
    device : str
        "llvm" (the CPU, default: its LLVM is checked first) or "cuda" (an NVIDIA GPU).

    Raises
    ------
    InputError
        If ``device`` is unknown, or its CUDA variant is unavailable (no GPU, no driver, or a
        Mitsuba wheel without CUDA variants).
    LLVMError
        If Dr.Jit's LLVM backend is missing or too old (llvm only; ``plugins.llvm``).
    """
    variant = variant_of(mode, device)
    if device == "llvm":
        from skyref.plugins.llvm import require_llvm

        require_llvm()
    import mitsuba as mi

    from skyref.plugins.fast import register_fast
    from skyref.plugins.medium import register_medium
    from skyref.plugins.phase import register_phase
    from skyref.plugins.sensors import register_sensors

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
