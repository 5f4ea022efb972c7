"""A disk cache for the precomputed tables of real-time models (Bruneton, Hillaire, ...).

A model's tables depend on the atmosphere and on the model's own settings (table sizes,
sample counts, scattering orders). They are stored as one ``.npz`` per key in
``$SKYREF_TABLES`` (default ``~/.cache/skyref/tables``), the key a SHA-256 of the
canonical JSON of the model name, ``Atmosphere.to_dict()`` and the settings, so that a
changed parameter can never reuse a stale table. Writes are atomic (``files.atomic_output``).
"""

import hashlib
import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from skyref.atmosphere.atmosphere import Atmosphere
from skyref.files import atomic_output

#: Bump when a model's table layout changes in a way its settings do not describe.
FORMAT = 1


def tables_folder() -> Path:
    """The folder of cached tables: ``$SKYREF_TABLES`` or ``~/.cache/skyref/tables``."""
    return Path(os.environ.get("SKYREF_TABLES", Path.home() / ".cache" / "skyref" / "tables"))


def table_key(model: str, atmosphere: Atmosphere, settings: dict[str, Any]) -> str:
    """Hex SHA-256 of what determines a model's tables.

    Parameters
    ----------
    model : str
        The model's name.
    atmosphere : Atmosphere
        The atmosphere.
    settings : dict
        The model's settings that shape its tables.

    Returns
    -------
    str
        64 hex digits.
    """
    content = {"format": FORMAT, "model": model, "atmosphere": atmosphere.to_dict(), "settings": settings}
    return hashlib.sha256(json.dumps(content, sort_keys=True, default=str).encode()).hexdigest()


def cached_tables(model: str, atmosphere: Atmosphere, settings: dict[str, Any],
                  build: Callable[[], dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """The tables ``build()`` returns (name → array), read from the cache when present.

    An unreadable cache file (truncated by hand, another numpy) is rebuilt, not trusted.

    Parameters
    ----------
    model : str
        The model's name (the file's prefix).
    atmosphere : Atmosphere
        The atmosphere.
    settings : dict
        The model's settings that shape its tables.
    build : callable
        Builds the tables when the cache has none.

    Returns
    -------
    dict of str to numpy.ndarray
        The tables.
    """
    folder = tables_folder()
    path = folder / f"{model}-{table_key(model, atmosphere, settings)[:24]}.npz"
    if path.is_file():
        try:
            with np.load(path) as stored:
                return {name: stored[name] for name in stored.files}
        except (OSError, ValueError):
            pass
    tables = build()
    folder.mkdir(parents=True, exist_ok=True)
    with atomic_output(path, ".npz") as temporary:
        with open(temporary, "wb") as handle:
            np.savez(handle, **tables)
    return tables
