"""Registries of the classes a TOML table names by its ``type`` (density profiles, phase functions).

A base class keeps a dict ``type → class`` and calls :func:`register` from its ``__init_subclass__``,
so that defining a subclass with ``kind="..."`` is all it takes for the loader to build it.
"""


def register_kind(registry: dict[str, type], cls: type, kind: str, what: str) -> None:
    """Add ``cls`` to ``registry`` under the TOML type ``kind`` and set ``cls.kind``.

    Parameters
    ----------
    registry : dict of str to type
        The family's registry, TOML type → class; changed in place.
    cls : type
        The class to register.
    kind : str
        Its TOML ``type``.
    what : str
        The family's name in the error message ("density profile", "phase function").

    Raises
    ------
    TypeError
        If another class already has that type.
    """
    if kind in registry:
        raise TypeError(f"{what} type {kind!r} is already {registry[kind].__name__}")
    cls.kind = kind
    registry[kind] = cls
