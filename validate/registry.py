"""The registry of sky models: the built-in ones by name, a user's registered or named by path.

It sits above the plugins (``docs/ARCHITECTURE.md``) because a built-in model may render with
Mitsuba (Hosek–Wilkie, ``skyref.plugins.hosek_wilkie``); built-in models are listed by import path,
so that nothing heavy is imported until a model is used. A user's model is any object with the
interface of ``skyref.atmosphere.models.base.SkyModel`` (or ``AerialModel``, ``SunModel``): register
it with ``register(model)`` or name it as ``package.module:attribute`` (a module on ``sys.path``) or
``path/to/file.py:attribute``. Either way it is checked (``base.check_model``) before any work, and
names are unique: ``register`` refuses a built-in's name or one already registered for another
object, and ``unique_models`` refuses two models of one name scored together (one would silently
replace the other's row). A model imported by its path may carry a built-in's name when scored
without that built-in (a changed copy scored against a baseline of the original, the regression
recipe).
"""

import hashlib
import importlib
import importlib.util
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

from skyref.atmosphere.models.base import check_model, model_name
from skyref.errors import InputError, one_line

#: name → "module:attribute" of the built-in models.
BUILT_IN = {
    "fog-linear": "skyref.atmosphere.models.fog:LINEAR",
    "fog-exp": "skyref.atmosphere.models.fog:EXP",
    "fog-exp2": "skyref.atmosphere.models.fog:EXP2",
    "fog-best-fit": "skyref.atmosphere.models.fog:BEST_FIT",
    "hoffman-preetham-2002": "skyref.atmosphere.models.hoffman_preetham:MODEL",
    "preetham-1999": "skyref.atmosphere.models.preetham:MODEL",
    "hosek-wilkie-2012": "skyref.plugins.hosek_wilkie:MODEL",
    "nishita-1993": "skyref.atmosphere.models.nishita:MODEL",
    "oneil-2005": "skyref.atmosphere.models.oneil:MODEL",
    "bruneton-2017": "skyref.atmosphere.models.bruneton:MODEL",
    "hillaire-2020": "skyref.atmosphere.models.hillaire:MODEL",
    "hillaire-2020-original": "skyref.atmosphere.models.hillaire:MODEL_ORIGINAL",
    "beer-lambert-flat": "skyref.atmosphere.models.sun_transmittance:BEER_LAMBERT_MODEL",
    "kasten-young-1989": "skyref.atmosphere.models.sun_transmittance:KASTEN_YOUNG_MODEL",
    "chapman": "skyref.atmosphere.models.sun_transmittance:CHAPMAN_MODEL",
}

_registered: dict[str, Any] = {}


def register(model: Any) -> None:
    """Add a model object to the registry under its ``name``.

    The model needs a ``name``, a ``description``, ``capabilities`` and the methods its capabilities
    promise (``base.check_model``); it is checked before it is added. Registering the same object
    twice is allowed and changes nothing.

    Parameters
    ----------
    model : object
        A model with the interface of ``skyref.atmosphere.models.base.SkyModel`` (or ``AerialModel``,
        ``SunModel``).

    Raises
    ------
    InputError
        If ``model`` is not a model (``base.check_model``), or its name is a built-in's or another
        registered model's.
    """
    check_model(model, model_name(model))
    if model.name in BUILT_IN:
        raise InputError("model name", model.name, "is a built-in model's: give yours another name")
    if _registered.get(model.name, model) is not model:
        raise InputError("model name", model.name, "is already registered for another model: give yours "
                                                    "another name")
    _registered[model.name] = model


def _imported(path: str) -> Any:
    """The attribute named by ``package.module:attribute`` or by ``path/to/file.py:attribute``.

    The module is on ``sys.path``; the Python file is relative to the working directory or absolute.
    """
    module, _, attribute = path.rpartition(":")
    if not module or not attribute:
        raise InputError("model", path, "must be package.module:attribute or path/to/file.py:attribute")
    try:
        return getattr(_module_file(module, path) if module.endswith(".py") else importlib.import_module(module),
                       attribute)
    except (ImportError, AttributeError) as error:
        raise InputError("model", path, f"cannot be imported ({one_line(error)})") from None
    except Exception as error:  # the module itself raised while it was executed
        raise InputError("model", path, f"its module raised {type(error).__name__} on import: "
                                        f"{one_line(error)}") from None


def _module_file(file: str, path: str) -> ModuleType:
    """The Python file ``file`` imported as a module named after its resolved path.

    The name makes importing the same file twice give the same module and the same model objects.
    """
    resolved = Path(file).expanduser().resolve()
    if not resolved.is_file():
        raise InputError("model", path, f"no such Python file {file} (relative to {Path.cwd()})")
    name = f"skyref_user_model_{hashlib.sha256(str(resolved).encode()).hexdigest()[:16]}"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, resolved)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    return module


def model_names() -> list[str]:
    """Names of the built-in and registered models.

    Returns
    -------
    list of str
        The built-in models' names (in the order of ``BUILT_IN``), then the registered models' names
        (in the order they were registered).
    """
    return list(BUILT_IN) + [name for name in _registered if name not in BUILT_IN]


def get_model(name: str) -> Any:
    """A model by registry name, or by ``package.module:attribute`` or ``path/to/file.py:attribute``.

    A registered model comes first, then a built-in one (imported on first use); a model named by
    its import path or file is checked (``base.check_model``) and is not registered, so it does not
    shadow a built-in model of the same name.

    Parameters
    ----------
    name : str
        A name from ``model_names()``, ``package.module:attribute`` (the module on ``sys.path``) or
        ``path/to/file.py:attribute`` (relative to the working directory or absolute).

    Returns
    -------
    object
        The model.

    Raises
    ------
    InputError
        If the name is unknown, names a ``.py`` file without an attribute, cannot be imported, its
        module raises on import, or the object it names is not a model.
    """
    if name in _registered:
        return _registered[name]
    if name in BUILT_IN:
        return _imported(BUILT_IN[name])
    if ":" in name:  # not registered: it must not shadow a built-in model of the same name
        return check_model(_imported(name), name)
    if name.endswith(".py"):
        raise InputError("model", name, f"names a file, not the model in it: give {name}:ATTRIBUTE")
    raise InputError("model", name, f"unknown (models: {', '.join(model_names())}; or package.module:attribute, "
                                    "path/to/file.py:attribute)")


def unique_models(models: list[Any], source: str = "--model") -> list[Any]:
    """``models`` itself, checked that no two of them share a name.

    Two models of one name scored together would have one row silently replace the other's.

    Parameters
    ----------
    models : list of object
        The models to be scored together.
    source : str, optional
        Where the models were given (a command-line option such as ``--model``), for the error message.

    Returns
    -------
    list of object
        ``models``, unchanged.

    Raises
    ------
    InputError
        Naming ``source`` and the name, if two different models share a name or a model is given twice.
    """
    seen: dict[str, Any] = {}
    for model in models:
        other = seen.setdefault(model.name, model)
        if other is not model:
            raise InputError(source, model.name, "names two different models (a built-in's name, or two of "
                             "yours): every model scored together needs its own name")
    given_twice = [name for name in seen if sum(m.name == name for m in models) > 1]
    if given_twice:
        raise InputError(source, given_twice[0], "is given twice")
    return models
