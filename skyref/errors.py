"""The error types the command line turns into one line and an exit code, and the small checks that raise them.

Exit codes (``EXIT_CODES``; docs/CONTRACT.md): 0 success; 1 a failed check or a regression; 2 bad input
(``InputError``); 3 a model that raised or returned bad values (``ModelError``); 130 an interruption
(Ctrl-C: ``Interrupted``, saying what was kept and how to resume). The command line prints
``str(error)`` as a single line, without a traceback.
"""

import dataclasses
import difflib
import math
import reprlib
from collections.abc import Iterable, Mapping
from typing import Any


class InputError(ValueError):
    """A user-supplied value is invalid: exit code 2. The message names the field and the value.

    Parameters
    ----------
    field : str
        The name of the input (a key, an option, a path in a file).
    value : Any
        The value given.
    reason : str
        What is wrong with it, and where useful the remedy.
    """

    def __init__(self, field: str, value: Any, reason: str):
        self.field = field
        self.value = value
        self.reason = reason
        super().__init__(f"{field} = {value!r}: {reason}")


def one_line(text: Any, limit: int = 300) -> str:
    """``text`` as one line: its lines joined by " / ", cut to ``limit`` characters.

    Parameters
    ----------
    text : Any
        The text (``str`` of it).
    limit : int, optional
        Most characters (default 300); a longer line ends in "...".

    Returns
    -------
    str
        The line.
    """
    joined = " / ".join(part.strip() for part in str(text).splitlines() if part.strip())
    return joined if len(joined) <= limit else joined[:limit - 3] + "..."


class ModelError(Exception):
    """A model raised, or returned values that break its interface (``atmosphere.models.base``), on one Case.

    Exit code 3.

    Parameters
    ----------
    model : str
        The model's name.
    case_id : str
        The Case's id.
    what : str
        What was wrong: the exception, or the shape got and expected, or how many values were NaN
        or negative (made one line).
    """

    def __init__(self, model: str, case_id: str, what: str):
        self.model = model
        self.case_id = case_id
        self.what = one_line(what)
        super().__init__(f"model {model} on Case {case_id}: {self.what}")


class Interrupted(Exception):
    """The work was interrupted (Ctrl-C): exit code 130.

    Parameters
    ----------
    kept : str
        What finished work was kept.
    resume : str
        How to go on from it.
    """

    def __init__(self, kept: str, resume: str):
        self.kept = kept
        self.resume = resume
        super().__init__(f"interrupted; {kept}; {resume}")


#: The exit code of each error type; 0 is success and 1 a failed check or a regression.
EXIT_CODES = {InputError: 2, ModelError: 3, Interrupted: 130}


def interruption(error: BaseException) -> bool:
    """Whether an error is a KeyboardInterrupt or was caused by one.

    Mitsuba's render turns the KeyboardInterrupt of Ctrl-C into a RuntimeError whose ``__cause__``
    it is; the chain of causes and contexts is followed.

    Parameters
    ----------
    error : BaseException
        The error.

    Returns
    -------
    bool
        True if a KeyboardInterrupt is in its chain.
    """
    seen = set()
    while error is not None and id(error) not in seen:
        if isinstance(error, KeyboardInterrupt):
            return True
        seen.add(id(error))
        error = error.__cause__ or error.__context__
    return False


def finite(field: str, value: Any) -> float:
    """``value`` as a float, checked to be a finite number.

    Parameters
    ----------
    field : str
        The name the error message gives the value.
    value : Any
        The value.

    Returns
    -------
    float
        The value.

    Raises
    ------
    InputError
        If it is not a finite number (a bool or a string, such as TOML's ``true`` or ``"1e3"``, is
        not a number).
    """
    if isinstance(value, bool | str | bytes):
        raise InputError(field, value, "must be a number")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(field, value, "must be a number") from None
    if not math.isfinite(x):
        raise InputError(field, value, "must be finite")
    return x


def finite_text(field: str, text: str) -> float:
    """The finite number that a text spells (an environment variable, a plugin's string property).

    Parameters
    ----------
    field : str
        The name the error message gives the text.
    text : str
        The text.

    Returns
    -------
    float
        The number.

    Raises
    ------
    InputError
        If the text is not a finite number.
    """
    try:
        return finite(field, float(text))
    except ValueError:
        raise InputError(field, text, "must be a number") from None


def positive(field: str, value: Any) -> float:
    """``value`` as a float, checked to be finite and > 0.

    Parameters
    ----------
    field : str
        The name the error message gives the value.
    value : Any
        The value.

    Returns
    -------
    float
        The value.

    Raises
    ------
    InputError
        Unless it is a finite number > 0.
    """
    x = finite(field, value)
    if x <= 0:
        raise InputError(field, value, "must be > 0")
    return x


def non_negative(field: str, value: Any) -> float:
    """``value`` as a float, checked to be finite and ≥ 0.

    Parameters
    ----------
    field : str
        The name the error message gives the value.
    value : Any
        The value.

    Returns
    -------
    float
        The value.

    Raises
    ------
    InputError
        Unless it is a finite number ≥ 0.
    """
    x = finite(field, value)
    if x < 0:
        raise InputError(field, value, "must be >= 0")
    return x


def in_range(field: str, value: Any, low: float, high: float, *, open_ends: bool = False) -> float:
    """``value`` as a float, checked to lie in [low, high] (or (low, high) with ``open_ends``).

    Parameters
    ----------
    field : str
        The name the error message gives the value.
    value : Any
        The value.
    low, high : float
        The bounds, in the value's units.
    open_ends : bool, optional
        Exclude the bounds (default False).

    Returns
    -------
    float
        The value.

    Raises
    ------
    InputError
        Unless it is a finite number inside the range.
    """
    x = finite(field, value)
    inside = low < x < high if open_ends else low <= x <= high
    if not inside:
        brackets = f"({low}, {high})" if open_ends else f"[{low}, {high}]"
        raise InputError(field, value, f"must lie in {brackets}")
    return x


def table(x_field: str, xs: Any, y_field: str, ys: Any, *, minimum: int = 2,
          x_check=finite) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """A tabulated function's (xs, ys) as float tuples, checked.

    Parameters
    ----------
    x_field, y_field : str
        The names the error message gives the xs and the ys.
    xs, ys : Any
        The abscissae and values, any units.
    minimum : int, optional
        The fewest points (default 2).
    x_check : callable, optional
        ``x_check(field, x)`` checks and converts each x (default ``finite``).

    Returns
    -------
    tuple of tuple of float
        (xs, ys).

    Raises
    ------
    InputError
        Unless there are at least ``minimum`` points, one y per x, xs strictly increasing and
        passing ``x_check``, ys finite and ≥ 0.
    """
    xs_checked = tuple(x_check(x_field, x) for x in xs)
    ys_checked = tuple(non_negative(y_field, y) for y in ys)
    if len(xs_checked) < minimum or len(xs_checked) != len(ys_checked):
        raise InputError(x_field, list(xs), f"need at least {minimum} points, one value each")
    if any(b <= a for a, b in zip(xs_checked, xs_checked[1:])):
        raise InputError(x_field, list(xs), "must increase strictly")
    return xs_checked, ys_checked


_REPR = reprlib.Repr()
_REPR.maxlevel = 2


class _Abbreviated:
    """A table or array shown in a message by ``reprlib`` (a few items, then ``...``).

    So that a misspelt ``[[constituents]]`` full of tabulated values still gives a short line.
    """

    def __init__(self, value: Any):
        self.value = value

    def __repr__(self) -> str:
        """The value abbreviated by ``reprlib``."""
        return _REPR.repr(self.value)


def _shown(value: Any) -> Any:
    """``value`` as a message shows it: tables and arrays abbreviated."""
    return _Abbreviated(value) if isinstance(value, (dict, list)) else value


def nearest(name: Any, valid: Iterable[str]) -> str | None:
    """The valid name nearest to a name (difflib's close matches).

    Parameters
    ----------
    name : Any
        The name given (a non-string has no near name).
    valid : Iterable of str
        The valid names.

    Returns
    -------
    str or None
        The nearest valid name, or None if none is near.
    """
    near = difflib.get_close_matches(name, sorted(valid), n=1) if isinstance(name, str) else []
    return near[0] if near else None


def checked_keys(data: Any, allowed: Iterable[str], where: str) -> dict[str, Any]:
    """A table (a dict), checked to have only allowed keys.

    Parameters
    ----------
    data : Any
        The table.
    allowed : Iterable of str
        The keys it may have.
    where : str
        The table's path in the file: "" for the top level, ``planet``,
        ``constituents[1].density`` (constituents counted from 0).

    Returns
    -------
    dict of str to Any
        ``data`` itself.

    Raises
    ------
    InputError
        If ``data`` is not a table, or naming the first unknown key in file order by its path
        (``planet.ground_albdo``) and the nearest allowed key, e.g.
        ``planet.ground_albdo = 0.9: unknown key (did you mean ground_albedo?)``.
    """
    if not isinstance(data, dict):
        raise InputError(where or "atmosphere", _shown(data), "must be a table")
    allowed = set(allowed)
    for key, value in data.items():
        if key not in allowed:
            near = nearest(key, allowed)
            hint = f"did you mean {near}?" if near else f"valid keys: {', '.join(sorted(allowed)) or 'none'}"
            raise InputError(f"{where}.{key}" if where else key, _shown(value),
                             f"unknown {'key' if where else 'top-level key'} ({hint})")
    return data


def typed_from_dict(data: Any, kinds: Mapping[str, type], where: str) -> Any:
    """The object a typed table describes: ``kinds[data["type"]](**other keys)``.

    Parameters
    ----------
    data : Any
        The table, with a ``type`` key.
    kinds : Mapping of str to type
        Type name → dataclass; arrays of the table become tuples.
    where : str
        The table's path in the file (``checked_keys``).

    Returns
    -------
    Any
        The dataclass instance.

    Raises
    ------
    InputError
        If ``data`` is not a table, its type is not one of ``kinds`` (``where.type``, with the
        nearest type), a key is not a field of that type (``checked_keys``) or a field is missing
        (``where``).
    """
    if not isinstance(data, dict):
        raise InputError(where, _shown(data), "must be a table")
    kind = data.get("type")
    if not isinstance(kind, str) or kind not in kinds:
        near = nearest(kind, kinds)
        hint = f" (did you mean {near}?)" if near else ""
        raise InputError(f"{where}.type", kind, f"must be one of {', '.join(kinds)}{hint}")
    cls = kinds[kind]
    checked_keys(data, {"type", *(f.name for f in dataclasses.fields(cls) if f.init)}, where)
    fields = {k: tuple(v) if isinstance(v, list) else v for k, v in data.items() if k != "type"}
    try:
        return cls(**fields)
    except TypeError as error:
        raise InputError(where, _shown(data), f"bad fields ({error})") from None
