"""YAML -> frozen dataclasses, validated in one place.

Every error names the file, the dotted key, the value and what was expected. Numbers may be written
as expressions of ``pi``, ``deg`` (= pi/180), ``e``, ``sqrt``, ``sin``, ``cos``, e.g.
``sigma: 10*deg`` or ``sigma: sqrt(10*pi/180)``; angles are radians after that.
"""

from __future__ import annotations

import ast
import dataclasses
import math
import operator
import types
import typing
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import yaml


class ConfigError(Exception):
    """A bad configuration: ``source`` (file or --set), dotted ``key``, and what was expected."""

    def __init__(self, source: str, key: str, message: str):
        self.source, self.key, self.message = source, key, message
        super().__init__(f"{source}: {key}: {message}" if key else f"{source}: {message}")


class Invalid(Exception):
    """Raised by a dataclass ``validate`` hook: ``key`` relative to the dataclass, and the reason."""

    def __init__(self, key: str, message: str):
        self.key, self.message = key, message
        super().__init__(message)


# ---------------------------------------------------------------- numeric expressions

_NAMES = {"pi": math.pi, "deg": math.pi / 180.0, "e": math.e}
_FUNCS = {"sqrt": math.sqrt, "sin": math.sin, "cos": math.cos, "radians": math.radians}
_BINOPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv, ast.Pow: operator.pow}


MAX_EXPRESSION = 200   # characters: a config number is a short formula, not a program
# times and penalties are summed in float64 and stored in float32: a number beyond these
# magnitudes (M = 1e300 overflows to inf) gives a table of inf or noise, so the validator refuses it
MAX_MAGNITUDE = 1e12
MIN_POSITIVE = 1e-15  # for fields that must be > 0 (speeds, steps, tolerances): 1/h^2 stays finite
MAX_INT = 10 ** 12     # whole numbers (points, sweeps, counts) beyond this are never meant
MAX_CONFIG_BYTES = 1 << 20


def eval_number(text: str) -> float:
    """Evaluate a small arithmetic expression safely (no names but pi, deg, e and a few functions).
    ValueError for anything else, including expressions over MAX_EXPRESSION characters."""
    if len(text) > MAX_EXPRESSION:
        raise ValueError(text)

    def ev(node):
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(
                node.value, bool):
            return float(node.value)
        if isinstance(node, ast.Name) and node.id in _NAMES:
            return _NAMES[node.id]
        if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
            return _BINOPS[type(node.op)](ev(node.left), ev(node.right))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            v = ev(node.operand)
            return -v if isinstance(node.op, ast.USub) else v
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in _FUNCS
                and len(node.args) == 1 and not node.keywords):
            return _FUNCS[node.func.id](ev(node.args[0]))
        raise ValueError(text)

    try:
        with warnings.catch_warnings():
            # Python warns on stderr about text such as "1or 2" before parsing it; the expression
            # is accepted or refused here with one config error, so the warning is noise
            warnings.simplefilter("ignore", SyntaxWarning)
            tree = ast.parse(text.strip(), mode="eval")
        return float(ev(tree))
    except (RecursionError, MemoryError):  # deeply nested brackets
        raise ValueError(text) from None


# ---------------------------------------------------------------- checks carried in field metadata

def spec(default: Any = dataclasses.MISSING, *, gt: float | None = None, ge: float | None = None,
         le: float | None = None, lt: float | None = None, help: str = "", key: str | None = None) -> Any:
    """A dataclass field with bounds and a help text (shown in the schema docs and errors);
    ``key``: its YAML key when that differs from the field's name (a YAML key kept for old
    configs and tables whose name would say less in the code, e.g. ``model.model``). The bounds
    of a list field (``tuple[float, ...]``, also nested) hold for every number in it."""
    meta = {"gt": gt, "ge": ge, "le": le, "lt": lt, "help": help, "key": key}
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda: default, metadata=meta)
    return field(default=default, metadata=meta)


def yaml_key(f: dataclasses.Field) -> str:
    """The YAML key of dataclass field ``f``: its ``spec(key=...)`` or its name."""
    return f.metadata.get("key") or f.name


def _bounds_text(meta) -> str:
    parts = []
    for k, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
        if meta.get(k) is not None:
            parts.append(f"{sym} {meta[k]:g}")
    return " and ".join(parts)


def _numbers(value, raw, key: str):
    """(key, number, its YAML text) of a number, or of every number in a (nested) list, keyed
    ``key[i]`` (``key[i][j]``, ...): what a field's bounds apply to. Items that are sections
    (dataclasses) or strings carry no bounds of the field's own."""
    if isinstance(value, tuple):
        for i, (v, r) in enumerate(zip(value, raw)):
            yield from _numbers(v, r, f"{key}[{i}]")
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        yield key, value, raw


def _check_field(value, raw, meta, key: str, source: str) -> None:
    """ConfigError naming the key (``key[i]`` for a list item) of the first number of ``value``
    outside the field's bounds ``meta``; ``raw``: the YAML value, shown as written."""
    for k, v, r in _numbers(value, raw, key):
        if not _check_bounds(v, meta):
            raise ConfigError(source, k, f"got {_short(r)}; expected a value {_bounds_text(meta)}")
        if isinstance(v, float) and meta.get("gt") == 0 and v < MIN_POSITIVE:
            raise ConfigError(source, k, f"got {_short(r)}; expected a value >= {MIN_POSITIVE:g} "
                              "(smaller positive values overflow the chain's rates)")


def _check_bounds(value, meta) -> bool:
    ok = True
    if meta.get("gt") is not None:
        ok &= value > meta["gt"]
    if meta.get("ge") is not None:
        ok &= value >= meta["ge"]
    if meta.get("lt") is not None:
        ok &= value < meta["lt"]
    if meta.get("le") is not None:
        ok &= value <= meta["le"]
    return bool(ok)


# ---------------------------------------------------------------- conversion

def _convert(tp, value, key: str, source: str):
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        inner = [a for a in args if a is not type(None)]
        return _convert(inner[0], value, key, source)
    if origin is Literal:
        if value not in args:
            raise ConfigError(source, key, f"got {_short(value)}; expected one of {', '.join(map(repr, args))}")
        return value
    if dataclasses.is_dataclass(tp):
        return build(tp, value, source, key)
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(source, key, f"got {_short(value)}; expected a list")
        if len(value) > 10_000:
            raise ConfigError(source, key, f"got a list of {len(value)} items; expected at most 10000")
        item = args[0]
        out = tuple(_convert(item, v, f"{key}[{i}]", source) for i, v in enumerate(value))
        if len(out) == 0:
            raise ConfigError(source, key, "got an empty list; expected at least one item")
        return out
    if tp is float:
        if isinstance(value, bool):
            raise ConfigError(source, key, f"got {value!r}; expected a number")
        if isinstance(value, (int, float)):
            v = float(value)
        elif isinstance(value, str):
            try:
                v = eval_number(value)
            except (ValueError, TypeError, SyntaxError, ZeroDivisionError, OverflowError):
                raise ConfigError(source, key, f"got {_short(value)}; expected a number or an expression "
                                  f"of pi, deg, sqrt, ... (at most {MAX_EXPRESSION} characters)") from None
        else:
            raise ConfigError(source, key, f"got {_short(value)}; expected a number")
        if not math.isfinite(v):
            raise ConfigError(source, key, f"got {_short(value)}; expected a finite number")
        if abs(v) > MAX_MAGNITUDE:
            raise ConfigError(source, key, f"got {_short(value)}; expected a magnitude of at most "
                              f"{MAX_MAGNITUDE:g} (beyond it float arithmetic loses the result)")
        return v
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(source, key, f"got {_short(value)}; expected a whole number")
        if abs(value) > MAX_INT:
            raise ConfigError(source, key, f"got {_short(value)}; expected a whole number of at most {MAX_INT:.0e}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(source, key, f"got {_short(value)}; expected true or false")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(source, key, f"got {_short(value)}; expected a string")
        if len(value) > 4096 or "\0" in value:
            raise ConfigError(source, key, f"got {_short(value)}; expected a string of at most 4096 "
                              "characters without NUL")
        return value
    raise TypeError(f"unsupported config type {tp!r} at {key}")


def _short(value) -> str:
    """``repr(value)`` cut to one readable line (error messages stay one line)."""
    text = repr(value).replace("\n", " ")
    return text if len(text) <= 80 else text[:60] + f"... ({len(text)} characters)"


def build(cls, data, source: str, prefix: str = ""):
    """Build dataclass ``cls`` from a YAML mapping, rejecting unknown keys and bad values."""
    where = prefix or "(top level)"
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(source, where, f"got {_short(data)}; expected a mapping of keys")
    hints = typing.get_type_hints(cls)
    flds = [f for f in dataclasses.fields(cls) if f.init]
    names = [yaml_key(f) for f in flds]
    dot = f"{prefix}." if prefix else ""
    for k in data:
        if k not in names:
            shown = k if isinstance(k, str) and k.isprintable() and len(k) <= 80 else _short(k)
            raise ConfigError(source, f"{dot}{shown}",
                              f"unknown key; expected one of {', '.join(names)}")
    kwargs = {}
    for f, name in zip(flds, names):
        key = f"{dot}{name}"
        if name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ConfigError(source, key, "missing; this key is required"
                                  + (f" ({f.metadata['help']})" if f.metadata.get("help") else ""))
            continue
        value = _convert(hints[f.name], data[name], key, source)
        _check_field(value, data[name], f.metadata, key, source)
        kwargs[f.name] = value
    obj = cls(**kwargs)
    validate = getattr(obj, "validate", None)
    if validate is not None:
        try:
            validate()
        except Invalid as exc:
            raise ConfigError(source, f"{dot}{exc.key}" if exc.key else where, exc.message) from None
    return obj


def to_plain(obj) -> Any:
    """A dataclass tree as plain YAML-able data (tuples become lists)."""
    if dataclasses.is_dataclass(obj):
        return {yaml_key(f): to_plain(getattr(obj, f.name)) for f in dataclasses.fields(obj) if f.init}
    if isinstance(obj, tuple):
        return [to_plain(v) for v in obj]
    return obj


# ---------------------------------------------------------------- files and --set overrides

def read_yaml(path: str | Path) -> dict:
    """The YAML mapping in ``path``; ConfigError for a missing, unreadable or non-mapping file."""
    path = Path(path)
    src = str(path)
    try:
        with open(path, "rb") as fh:  # bounded: a device such as /dev/zero never ends
            raw = fh.read(MAX_CONFIG_BYTES + 1)
        if len(raw) > MAX_CONFIG_BYTES:
            raise ConfigError(src, "", f"more than {MAX_CONFIG_BYTES} bytes; expected a config of at most "
                              f"{MAX_CONFIG_BYTES} bytes")
        text = raw.decode("utf-8")
    except FileNotFoundError:
        raise ConfigError(src, "", "no such file") from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ConfigError(src, "", f"cannot read the file ({exc.__class__.__name__})") from None
    data = parse_yaml(text, src)
    if not isinstance(data, dict):
        raise ConfigError(src, "", "expected a YAML mapping (key: value lines) at the top level")
    return data


def parse_yaml(text: str, src: str):
    """``yaml.safe_load(text)``; ConfigError naming ``src`` for invalid or absurdly nested YAML."""
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        raise ConfigError(src, "", f"not valid YAML{where}") from None
    except (RecursionError, MemoryError):
        raise ConfigError(src, "", "YAML nested too deeply") from None


def apply_overrides(data: dict, sets: list[str]) -> dict:
    """Apply ``KEY=VALUE`` overrides (dotted keys, YAML values) to a copy of ``data``."""
    import copy

    data = copy.deepcopy(data)
    for item in sets:
        if "=" not in item:
            raise ConfigError("--set", item, "expected KEY=VALUE, e.g. grid.r.points=40")
        key, text = item.split("=", 1)
        key = key.strip()
        parts = key.split(".")
        if not key or any(not p for p in parts):
            raise ConfigError("--set", key, "expected a dotted key such as grid.r.points")
        try:
            value = yaml.safe_load(text) if text.strip() else ""
        except yaml.YAMLError:
            value = text
        except (RecursionError, MemoryError):
            raise ConfigError("--set", key, "value nested too deeply") from None
        node = data
        for i, p in enumerate(parts[:-1]):
            nxt = node.get(p)
            if nxt is None:
                nxt = node[p] = {}
            if not isinstance(nxt, dict):
                raise ConfigError("--set", ".".join(parts[: i + 1]), "is not a section; cannot set a key under it")
            node = nxt
        node[parts[-1]] = value
    return data


# ---------------------------------------------------------------- the solver (every problem)

# solver settings removed from the engine (their measurements: docs/results.md) that the configs
# stored in older tables still hold: how a table was solved does not change what it holds, so a
# stored config is read without them (``without_retired``); a config file that sets them is refused
RETIRED_SOLVER_KEYS = ("anderson", "correction")
RETIRED_SOLVER_METHODS = ("multigrid",)


def without_retired(data):
    """A stored config (``data``, parsed YAML) without the retired solver settings."""
    if not (isinstance(data, dict) and isinstance(data.get("solver"), dict)):
        return data
    solver = {k: v for k, v in data["solver"].items() if k not in RETIRED_SOLVER_KEYS
              and not (k == "method" and v in RETIRED_SOLVER_METHODS)}
    return {**data, "solver": solver}


@dataclass(frozen=True)
class SolverConfig:
    """How to solve: tolerance on max |dV| per sweep, limits and accelerations (see README)."""

    method: Literal["line", "gauss-seidel", "point"] = spec(
        "line", help="line: each line of the last (noise) axis solved exactly per sweep; "
        "gauss-seidel: point sweeps (the reference engine); point: the same point sweeps by a kernel "
        "specialised for the folded stencil of grids of up to 3 axes (lexicographic on any number of "
        "threads, mirror halves)")
    stop: Literal["error", "residual"] = spec(
        "error", help="error: stop when the estimated error left is below tol; residual: when a "
        "sweep changes no value by tol (on slowly contracting problems the error left is many times "
        "that change)")
    tol: float = spec(1e-6, gt=0, help="tolerance on the error estimate (stop: error) or on max |dV| per sweep")
    time_tol: float | None = spec(None, gt=0, help="tolerance for the expected-time table (default: tol)")
    max_sweeps: int = spec(200_000, ge=1, help="give up (converged = false) after this many sweeps")
    init: Literal["above", "zero"] = spec("above", help="start free cells at the penalty M (above) or 0")
    coarse_levels: int = spec(2, ge=0, le=6, help="solve on grids halved this many times first")
    policy_sweeps: int = spec(0, ge=0, le=50, help="fixed-policy sweeps after each Bellman sweep (modified policy "
                              "iteration: cheaper sweeps of the controls just chosen, which remove a slowly "
                              "decaying error; docs/engine.md)")
    extrapolate: bool = spec(True, help="remove the slowest error mode once it dominates (Aitken)")
    krylov: bool = spec(True, help="fixed-policy solves (the expected-time tables) by BiCGSTAB over line "
                        "sweep pairs first, then plain sweeps for the error stop (method line; removes the few slow "
                        "modes together; 64 bytes a cell; docs/engine.md)")
    policy_iteration: bool = spec(True, help="value solves by policy iteration, each policy's evaluation by the "
                                  "BiCGSTAB phase, then plain sweeps for the error stop (where krylov is in use: "
                                  "method line, a tol above rounding; otherwise value iteration; falls back to "
                                  "value iteration where an evaluation fails; docs/engine.md)")
    order: Literal["auto", "lexicographic", "zebra"] = spec(
        "auto", help="sweep order; auto: lexicographic on grids of up to 3 axes (methods line and point: in "
        "parallel wavefront tiles, the same result), zebra on 4-D grids and for gauss-seidel; zebra = parallel even/odd "
        "slabs of the first axis")
    mirror: bool = spec(True, help="where the problem is symmetric under reflection of the plane (every "
                        "relative and 4-D table with symmetric controls and an even number of bearings) solve "
                        "the half with phi in [-pi, 0] and unfold it (methods line and point; gauss-seidel solves "
                        "the whole grid): about half the memory and seconds; docs/engine.md")


def load(path: str | Path, sets: list[str] | None = None, problem: str | None = None):
    """Read, override and validate a problem config. Returns (config, effective_yaml_text)."""
    from .problems import PROBLEMS  # on demand: the problems import this module

    return load_as(path, sets, "problem", PROBLEMS.configs, problem)


def load_as(path: str | Path, sets: list[str] | None, kind: str, registry: Mapping[str, type],
            name: str | None = None):
    """Read ``path``, apply ``--set`` overrides and build the dataclass that ``registry`` (name ->
    config class; the problem and scenario registries import only the class asked for) gives for
    the file's ``kind`` key (``problem`` or ``scenario``), which must be ``name`` when given.
    Returns (config, effective_yaml_text)."""
    src = str(path)
    data = apply_overrides(read_yaml(path), sets or [])
    found = data.get(kind)
    if name is not None and found is None:
        data[kind] = found = name
    if not isinstance(found, str) or found not in registry:
        raise ConfigError(src, kind, f"got {_short(found)}; expected one of {', '.join(registry)}")
    if name is not None and found != name:
        raise ConfigError(src, kind, f"got {_short(found)}; this command {'solves' if kind == 'problem' else 'runs'} {name!r}")
    set_keys = {s.split("=", 1)[0].strip() for s in sets or []}
    try:
        cfg = build(registry[found], data, src)
    except ConfigError as exc:
        if any(exc.key == k or exc.key.startswith((k + ".", k + "[")) for k in set_keys):
            raise ConfigError(f"{src} (with --set {exc.key})", exc.key, exc.message) from None
        raise
    return cfg, yaml.safe_dump(to_plain(cfg), sort_keys=False)
