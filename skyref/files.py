"""Safe file writing shared by every module that writes: atomic replacement and a lock.

Nothing half-written is ever left under a final name: writers fill a temporary file
beside the target, which is flushed to disk and renamed onto it only when complete.
"""

import fcntl
import json
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from skyref.errors import InputError


@contextmanager
def atomic_output(path: str | os.PathLike, suffix: str) -> Iterator[Path]:
    """A temporary file beside a path to write to, renamed onto it on leaving the block.

    On leaving the block it is synced and renamed onto ``path``, or removed if the block raised,
    so ``path`` is either untouched or complete. The file gets the umask's usual permissions.

    Parameters
    ----------
    path : str or os.PathLike
        The final file.
    suffix : str
        The temporary file's suffix (e.g. ".exr").

    Yields
    ------
    Path
        The temporary file's path.

    Raises
    ------
    InputError
        If ``path``'s folder does not exist.
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise InputError("output", str(path), "its folder does not exist")
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    os.close(handle)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(temporary, 0o666 & ~umask)  # mkstemp's 0600 would make shared caches and reports private
    try:
        yield Path(temporary)
        with open(temporary, "rb") as written:
            os.fsync(written.fileno())
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def output_file(field: str, value: str | os.PathLike, suffix: str | None = None) -> Path:
    """An output file as a Path, checked before any work.

    Parameters
    ----------
    field : str
        The name the error message gives the file (an option).
    value : str or os.PathLike
        The file.
    suffix : str, optional
        The suffix it must end in (lower case), if any.

    Returns
    -------
    Path
        The file.

    Raises
    ------
    InputError
        Naming ``field`` unless the file ends in ``suffix`` (when given), is not an existing
        folder and its folder exists.
    """
    path = Path(value)
    if suffix is not None and path.suffix.lower() != suffix:
        raise InputError(field, str(value), f"must end in {suffix}")
    if path.is_dir():
        raise InputError(field, str(value), "is a folder: name a file to write")
    if not path.parent.is_dir():
        raise InputError(field, str(value), f"its folder {path.parent} does not exist")
    return path


def write_json(path: str | os.PathLike, data: dict[str, Any]) -> None:
    """Write a dict as JSON (indent 1, ending in a newline) atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    data : dict of str to Any
        JSON-serialisable data.

    Raises
    ------
    InputError
        If the file's folder does not exist.
    """
    with atomic_output(path, ".json") as temporary:
        temporary.write_text(json.dumps(data, indent=1) + "\n")


@contextmanager
def locked(path: str | os.PathLike) -> Iterator[None]:
    """An exclusive advisory lock held inside the block, so that two processes do not render the same thing at once.

    ``fcntl.flock`` on the file; the kernel releases it when the process dies.

    Parameters
    ----------
    path : str or os.PathLike
        The lock file (created if missing).

    Yields
    ------
    None
        Inside the block, the lock is held.
    """
    with open(path, "w") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)
