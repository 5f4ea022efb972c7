"""Dr.Jit's LLVM backend: check it before the first kernel is compiled.

Mitsuba's llvm variants compile every kernel with the system's libLLVM. Dr.Jit 1.5
with LLVM 15 (Debian 12's default) aborts the whole process with
``LLVM ERROR: Cannot select ... fminimum`` on the first kernel; LLVM 19 (Debian's
``libllvm19``) works and Dr.Jit finds it by itself. ``DRJIT_LIBLLVM_PATH`` points
Dr.Jit at a particular library.

``python -m skyref.plugins.llvm`` prints the verdict and exits 1 when unusable (the
Makefile uses it to decide whether to install ``libllvm19``).
"""

import sys

#: Oldest LLVM major version accepted for Dr.Jit 1.5: 15 (Debian 12's default) aborts on the first
#: kernel; 19 is what the set-up installs and the tests run on.
MINIMUM_LLVM_MAJOR = 16
#: What to do about a missing or too old LLVM, ending every error message.
INSTALL_HINT = "install LLVM 19 (Debian/Ubuntu: apt-get install libllvm19) or set DRJIT_LIBLLVM_PATH"


class LLVMError(RuntimeError):
    """Dr.Jit's LLVM backend is missing or too old to run Mitsuba's llvm variants."""


def llvm_version() -> tuple[int, int, int] | None:
    """Version of the libLLVM Dr.Jit loaded.

    Returns
    -------
    tuple of int or None
        (major, minor, patch), or None when Dr.Jit found no LLVM library.
    """
    import drjit as dr

    if not dr.has_backend(dr.JitBackend.LLVM):
        return None
    return tuple(dr.detail.llvm_version())


def problem(version: tuple[int, int, int] | None) -> str | None:
    """One-line description of what is wrong with an LLVM version for Dr.Jit.

    Parameters
    ----------
    version : tuple of int or None
        (major, minor, patch) as ``llvm_version`` returns it; None: no library found.

    Returns
    -------
    str or None
        The description with the install hint, or None if the version is fine.
    """
    if version is None:
        return f"Dr.Jit found no LLVM library; {INSTALL_HINT}"
    if version[0] < MINIMUM_LLVM_MAJOR:
        found = ".".join(map(str, version))
        return (f"Dr.Jit found LLVM {found}, which aborts with 'Cannot select ... fminimum'; "
                f"{INSTALL_HINT}")
    return None


def require_llvm() -> None:
    """Check that Dr.Jit's LLVM backend is usable, before the first kernel is compiled.

    Raises
    ------
    LLVMError
        With a one-line message, if Dr.Jit found no LLVM or one older than ``MINIMUM_LLVM_MAJOR``.
    """
    message = problem(llvm_version())
    if message:
        raise LLVMError(message)


def main() -> int:
    """Print the verdict on Dr.Jit's LLVM backend (``python -m skyref.plugins.llvm``).

    Returns
    -------
    int
        The exit status: 0 when the backend is usable, 1 otherwise.
    """
    message = problem(llvm_version())
    print(message or "Dr.Jit LLVM backend: LLVM " + ".".join(map(str, llvm_version())))
    return 1 if message else 0


if __name__ == "__main__":
    sys.exit(main())
