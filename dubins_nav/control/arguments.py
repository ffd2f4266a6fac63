"""The checks of every argument of the public controllers (``dubins_nav.control.api``).

Each function takes the argument's name and the value the caller passed, returns the value in the
form the controllers compute with (a float, an int, a contiguous float array) and raises
``ValueError`` naming the argument otherwise, one line: ``<name>: expected <what>, got <value>``
(the style of docs/control.md's examples). Wrong types (a string, None, a dict where numbers
belong) are ValueErrors too, so one ``except ValueError`` catches every bad argument.

Counts are bounded before anything is allocated from them: a list's ``len`` is read before numpy
converts it, so a million obstacles are refused at the cost of one ``len``. The state checks are
on the hot path of every decision: one ``np.asarray``, a dtype and shape test and one finite test
(a sum, which is NaN or inf when any entry is; the exact per-entry test only when it is not
finite, as a sum of large finite numbers can overflow).
"""

from __future__ import annotations

import math
import numbers
import os
import reprlib

import numpy as np

from ..config import MAX_MAGNITUDE  # numeric options beyond this are never meant, as in the configs

MAX_RATES = 1000       # candidate turn rates searched per decision
MAX_REDS = 1000        # the intercept controller's reds: one look-ahead pass per red and candidate
MAX_TEAM = 100         # blues and reds of the team controller: (9.20) is solved on the N x M table
MAX_OBSTACLES = 10000  # obstacle centres per decision (the studies use up to 400)
MAX_PLANNER_OBSTACLES = 200  # the planner's graph: 16 corners per obstacle, searched densely, O((16 N)^2 N)
MAX_BUILDINGS = 1000   # the tracker's buildings: every call computes every building's shadow
MAX_SEARCH_WORK = 10 ** 7  # (search tree nodes) x (obstacles) of one chapter 11 search: its lookups and memory

_REPR = reprlib.Repr()
_REPR.maxstring, _REPR.maxother, _REPR.maxlist, _REPR.maxtuple = 40, 40, 6, 6
_NUMERIC = "iuf"  # numpy dtype kinds of numbers: ints, unsigned ints, floats (not bool, str, object)


def shown(value) -> str:
    """A short one-line form of ``value`` for a message: arrays by shape, the rest by a bounded repr
    (a million-item list is not printed)."""
    if isinstance(value, np.ndarray) and value.size > 6:
        return f"an array of shape {value.shape}"
    return _REPR.repr(value).replace("\n", " ")


def invalid(name: str, value, expected: str) -> ValueError:
    """The error for argument ``name``: ``<name>: expected <expected>, got <value>`` (raise it)."""
    return ValueError(f"{name}: expected {expected}, got {shown(value)}")


# ---------------------------------------------------------------- options

def path(name: str, value) -> str | os.PathLike:
    """A table file's path: a str or an os.PathLike (what exists there is the table loader's check)."""
    if isinstance(value, (str, os.PathLike)) and str(value):
        return value
    raise invalid(name, value, "a path to a table file (str or pathlib.Path)")


def choice(name: str, value, allowed: tuple[str, ...]) -> str:
    """One of the strings ``allowed``."""
    if isinstance(value, str) and value in allowed:
        return value
    raise invalid(name, value, f"one of {', '.join(allowed)}")


def flag(name: str, value) -> bool:
    """True or False (a Python or numpy bool; not a number or a string, whose truth is a guess)."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise invalid(name, value, "True or False")


def integer(name: str, value, lo: int, hi: int, what: str = "a whole number") -> int:
    """A whole number in [lo, hi] (an int or numpy integer; not a bool or a float)."""
    if isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_)) and lo <= value <= hi:
        return int(value)
    raise invalid(name, value, f"{what} {lo} .. {hi}")


def text(name: str, value, what: str) -> str:
    """A non-empty string [``what``] (a name the table checks, e.g. a group)."""
    if isinstance(value, str) and value:
        return value
    raise invalid(name, value, what)


def _real(value, lo: float, hi: float, open_lo: bool, open_hi: bool) -> float | None:
    """``value`` as a float when it is a finite real number within the bounds, else None."""
    if not isinstance(value, numbers.Real) or isinstance(value, (bool, np.bool_)):
        return None
    v = float(value)
    inside = math.isfinite(v) and (lo < v if open_lo else lo <= v) and (v < hi if open_hi else v <= hi)
    return v if inside else None


def _interval(lo: float, hi: float, open_lo: bool, open_hi: bool) -> str:
    return f"{'(' if open_lo else '['}{lo:g}, {hi:g}{')' if open_hi else ']'}"


def number(name: str, value, lo: float = -MAX_MAGNITUDE, hi: float = MAX_MAGNITUDE, *, open_lo: bool = False,
           open_hi: bool = False, what: str = "a number") -> float:
    """A finite real number from ``lo`` to ``hi`` (closed ends unless ``open_lo`` / ``open_hi``), as a
    float (an int or numpy number is fine; a bool is not); ``what`` names it in the message, e.g.
    ``"seconds"``."""
    v = _real(value, lo, hi, open_lo, open_hi)
    if v is None:
        raise invalid(name, value, f"{what} in {_interval(lo, hi, open_lo, open_hi)}")
    return v


def optional_number(name: str, value, lo: float = -MAX_MAGNITUDE, hi: float = MAX_MAGNITUDE, *,
                    open_lo: bool = False, open_hi: bool = False, what: str = "a number") -> float | None:
    """``number``, or None (an option whose None means its default or "off")."""
    if value is None:
        return None
    v = _real(value, lo, hi, open_lo, open_hi)
    if v is None:
        raise invalid(name, value, f"{what} in {_interval(lo, hi, open_lo, open_hi)} or None")
    return v


# ---------------------------------------------------------------- states (the hot path)

def count(name: str, value, most: int, what: str) -> None:
    """Refuse a sequence of more than ``most`` items before it is converted (its ``len`` only; a
    value without one is left to the shape checks)."""
    try:
        n = len(value)
    except TypeError:
        return
    if n > most:
        raise ValueError(f"{name}: expected at most {most} {what}, got {n}")


def _numbers(name: str, value, expected: str) -> np.ndarray:
    """``value`` as a numpy array of numbers (ValueError for strings, None, dicts, ragged lists)."""
    try:
        a = np.asarray(value)
    except (ValueError, TypeError):  # ragged nesting, objects numpy cannot hold
        raise invalid(name, value, expected) from None
    if a.dtype.kind not in _NUMERIC:
        raise invalid(name, value, expected)
    return a


def _finite(name: str, a: np.ndarray, value) -> None:
    """Every entry of the float array ``a`` finite (the sum first: one cheap pass)."""
    if not math.isfinite(a.sum()) and not np.isfinite(a).all():
        raise invalid(name, value, "finite numbers (no NaN or inf)")


def vector(name: str, value, cols: int, what: str) -> np.ndarray:
    """One finite row (cols,) of numbers [``what``], e.g. a pose (x, y, heading) or a point (x, y)."""
    a = _numbers(name, value, f"a sequence of {cols} numbers [{what}]")
    if a.shape != (cols,):
        raise ValueError(f"{name}: expected shape ({cols},) [{what}], got shape {a.shape}")
    a = np.ascontiguousarray(a, dtype=float)
    vals = a.tolist()  # a few Python floats: cheaper to sum than a numpy reduction
    if not math.isfinite(sum(vals)) and not all(map(math.isfinite, vals)):
        raise invalid(name, value, "finite numbers (no NaN or inf)")
    return a


def pose(name: str, value) -> np.ndarray:
    """A finite pose (3,): x, y (length unit), heading (rad)."""
    return vector(name, value, 3, "x, y, heading")


def point(name: str, value) -> np.ndarray:
    """A finite point (2,): x, y (length unit)."""
    return vector(name, value, 2, "x, y")


def rows(name: str, value, cols: int, what: str, most: int, least: int = 0) -> np.ndarray:
    """``value`` as a finite contiguous (N, cols) float array, least <= N <= most; one row (cols,)
    counts as N = 1 and an empty sequence as N = 0."""
    count(name, value, most, f"{what} rows")
    a = _numbers(name, value, f"a list of ({what}) rows")
    shape = a.shape
    if a.ndim == 1 and a.shape[0] == cols:
        a = a[None]
    elif a.ndim == 1 and a.size == 0:
        a = a.reshape(0, cols)
    if a.ndim != 2 or a.shape[1] != cols:
        raise ValueError(f"{name}: expected shape (N, {cols}) of {what} rows, got shape {shape}")
    if len(a) < least:
        raise ValueError(f"{name}: expected at least {least} {what} row{'s' if least > 1 else ''}, got {len(a)}")
    a = np.ascontiguousarray(a, dtype=float)
    _finite(name, a, value)
    return a


def rates(name: str, value, u_max: float, source: str, most: int = MAX_RATES) -> np.ndarray:
    """Candidate turn rates (U,) (rad/s), 1 <= U <= most, each finite and within +-u_max (the
    table ``source``'s vehicle)."""
    count(name, value, most, "turn rates")
    a = _numbers(name, value, "a list of turn rates (rad/s)")
    if a.ndim != 1 or a.size == 0:
        raise ValueError(f"{name}: expected a non-empty list of turn rates (rad/s), got shape {a.shape}")
    a = np.ascontiguousarray(a, dtype=float)
    _finite(name, a, value)
    if np.abs(a).max() > u_max * (1 + 1e-12):
        raise invalid(name, value, f"turn rates within +-u_max = {u_max:g} of {source}")
    return a
