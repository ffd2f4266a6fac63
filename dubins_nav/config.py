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
        return float(ev(ast.parse(text.strip(), mode="eval")))
    except (RecursionError, MemoryError):  # deeply nested brackets
        raise ValueError(text) from None


# ---------------------------------------------------------------- checks carried in field metadata

def spec(default: Any = dataclasses.MISSING, *, gt: float | None = None, ge: float | None = None,
         le: float | None = None, lt: float | None = None, help: str = "") -> Any:
    """A dataclass field with bounds and a help text (shown in the schema docs and errors)."""
    meta = {"gt": gt, "ge": ge, "le": le, "lt": lt, "help": help}
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda: default, metadata=meta)
    return field(default=default, metadata=meta)


def _bounds_text(meta) -> str:
    parts = []
    for k, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
        if meta.get(k) is not None:
            parts.append(f"{sym} {meta[k]:g}")
    return " and ".join(parts)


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
    names = [f.name for f in flds]
    dot = f"{prefix}." if prefix else ""
    for k in data:
        if k not in names:
            shown = k if isinstance(k, str) and k.isprintable() and len(k) <= 80 else _short(k)
            raise ConfigError(source, f"{dot}{shown}",
                              f"unknown key; expected one of {', '.join(names)}")
    kwargs = {}
    for f in flds:
        key = f"{dot}{f.name}"
        if f.name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ConfigError(source, key, "missing; this key is required"
                                  + (f" ({f.metadata['help']})" if f.metadata.get("help") else ""))
            continue
        value = _convert(hints[f.name], data[f.name], key, source)
        if isinstance(value, (int, float)) and not isinstance(value, bool) and not _check_bounds(
                value, f.metadata):
            raise ConfigError(source, key, f"got {_short(data[f.name])}; expected a value {_bounds_text(f.metadata)}")
        if isinstance(value, float) and f.metadata.get("gt") == 0 and value < MIN_POSITIVE:
            raise ConfigError(source, key, f"got {_short(data[f.name])}; expected a value >= {MIN_POSITIVE:g} "
                              "(smaller positive values overflow the chain's rates)")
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
        return {f.name: to_plain(getattr(obj, f.name)) for f in dataclasses.fields(obj) if f.init}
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


# ---------------------------------------------------------------- the schema

def check_controls(key: str, controls: tuple[float, ...]) -> None:
    """A control set: at most 100 distinct values (the kernels store control indices as int8)."""
    if len(set(controls)) != len(controls) or len(controls) > 100:
        raise Invalid(key, "expected at most 100 distinct values")


def check_tail_fits(grid: "RelativeGridConfig", key: str, inner: float, outer: float) -> None:
    """The sets of the relative problems: ``inner`` must hold the first row, ``outer`` < R_max."""
    if inner < grid.r.lo:
        raise Invalid(key, f"got {inner:g}; expected >= grid.r.lo = {grid.r.lo:g} (the set must "
                      "contain at least the first row)")
    if outer >= grid.r.hi:
        raise Invalid("model.tail.r_max", f"got {outer:g}; expected a tail shorter than the grid "
                      f"(grid.r.hi = {grid.r.hi:g})")


@dataclass(frozen=True)
class SolverConfig:
    """How to solve: tolerance on max |dV| per sweep, limits and accelerations (see README)."""

    method: Literal["line", "gauss-seidel", "multigrid"] = spec(
        "line", help="line: each line of the last (noise) axis solved exactly per sweep; "
        "gauss-seidel: point sweeps (the reference engine); multigrid: FAS cycles over coarser grids "
        "with line sweeps (fast on smooth slow modes, see docs/engine.md)")
    stop: Literal["error", "residual"] = spec(
        "error", help="error: stop when the estimated error left is below tol; residual: when a "
        "sweep changes no value by tol (an error estimate 10-10,000x larger on slow problems)")
    tol: float = spec(1e-6, gt=0, help="tolerance on the error estimate (stop: error) or on max |dV| per sweep")
    time_tol: float | None = spec(None, gt=0, help="tolerance for the expected-time table (default: tol)")
    max_sweeps: int = spec(200_000, ge=1, help="give up (converged = false) after this many sweeps")
    init: Literal["above", "zero"] = spec("above", help="start free cells at the penalty M (above) or 0")
    coarse_levels: int = spec(2, ge=0, le=6, help="solve on grids halved this many times first")
    policy_sweeps: int = spec(0, ge=0, help="fixed-policy sweeps after each Bellman sweep (modified PI)")
    extrapolate: bool = spec(True, help="remove the slowest error mode once it dominates (Aitken)")
    order: Literal["auto", "lexicographic", "zebra"] = spec(
        "auto", help="sweep order; zebra = parallel even/odd slabs of the first axis")


@dataclass(frozen=True)
class RadialAxisConfig:
    """A distance axis: ``points`` from ``lo`` to ``hi`` inclusive."""

    lo: float = spec(gt=0, help="smallest distance on the grid")
    hi: float = spec(gt=0, help="largest distance on the grid (R_max)")
    points: int = spec(ge=3, help="number of grid points")

    def validate(self) -> None:
        if not self.hi > self.lo:
            raise Invalid("hi", f"got {self.hi:g}; expected a value > lo = {self.lo:g}")


@dataclass(frozen=True)
class AngleAxisConfig:
    """A full-circle angle axis on [-pi, pi): give ``step`` (e.g. 5*deg) or ``points``."""

    step: float | None = spec(None, gt=0, le=math.pi, help="angle step (radians; write 5*deg)")
    points: int | None = spec(None, ge=4, help="number of points around the circle")

    def validate(self) -> None:
        if (self.step is None) == (self.points is None):
            raise Invalid("", "expected exactly one of step or points")
        if self.step is not None:
            n = 2 * math.pi / self.step
            if abs(n - round(n)) > 1e-6 * n:
                raise Invalid("step", f"got {self.step:g} rad; expected a step that divides 2*pi evenly")

    @property
    def n(self) -> int:
        return self.points if self.points is not None else int(round(2 * math.pi / self.step))


@dataclass(frozen=True)
class RelativeGridConfig:
    """The (r, phi, alpha) grid of the vehicle-vehicle problems."""

    r: RadialAxisConfig
    phi: AngleAxisConfig
    alpha: AngleAxisConfig


@dataclass(frozen=True)
class TailSectorConfig:
    """Tail sector (9.7): r <= r_max, |phi| <= phi_max, |alpha| <= alpha_max."""

    r_max: float = spec(gt=0, help="length of the tail sector")
    phi_max: float = spec(gt=0, le=math.pi, help="bearing half-width (radians)")
    alpha_max: float = spec(gt=0, le=math.pi, help="heading-alignment half-width (radians)")


@dataclass(frozen=True)
class InspectionModelConfig:
    """Chapter 6/9: blue (controlled) inspects red (random-walk heading), eqs. (9.11)-(9.16)."""

    v_blue: float = spec(gt=0, help="blue (UAV) speed")
    v_red: float = spec(ge=0, help="red (ground vehicle) speed")
    sigma_red: float = spec(ge=0, help="red heading noise scale (rad / sqrt(s))")
    controls: tuple[float, ...] = spec(help="blue turn rates (rad/s)")
    tail: TailSectorConfig = spec(help="the tail sector to enter")
    penalty: float = spec(1e4, gt=0, help="terminal cost M of the penalty set")
    penalty_set: Literal["complement", "literal"] = spec(
        "complement", help="P = near but not in the sector (complement) or (9.16) read literally")
    generator: Literal["consistent", "text"] = spec(
        "consistent", help="diffusion sigma^2/2 (consistent) or sigma^2 as (9.17) prints it")

    def validate(self) -> None:
        if not self.v_blue > self.v_red:
            raise Invalid("v_red", f"got {self.v_red:g}; expected a speed below v_blue = {self.v_blue:g}")
        check_controls("controls", self.controls)


@dataclass(frozen=True)
class InspectionConfig:
    """``dubins-nav solve inspection``: the chapter 6/9 one-on-one inspection table."""

    problem: Literal["inspection"]
    model: InspectionModelConfig
    grid: RelativeGridConfig
    solver: SolverConfig = spec(SolverConfig())

    def validate(self) -> None:
        check_tail_fits(self.grid, "model.tail.r_max", self.model.tail.r_max, self.model.tail.r_max)


@dataclass(frozen=True)
class ChaseTailConfig:
    """Tail sector (7.14): r_min < r <= r_max, |phi| <= phi_max, |alpha| <= alpha_max; the
    collision disc (7.15) is r <= r_min. The same for both vehicles' tails."""

    r_min: float = spec(gt=0, help="collision radius")
    r_max: float = spec(gt=0, help="tail sector length")
    phi_max: float = spec(gt=0, le=math.pi, help="bearing half-width (radians)")
    alpha_max: float = spec(gt=0, le=math.pi, help="heading-alignment half-width (radians)")

    def validate(self) -> None:
        if not self.r_max > self.r_min:
            raise Invalid("r_max", f"got {self.r_max:g}; expected a value > r_min = {self.r_min:g}")


@dataclass(frozen=True)
class TailchaseModelConfig:
    """Chapters 4 and 7: blue B wants red R's tail; R's intent is unknown and may be B's tail."""

    v_blue: float = spec(gt=0, help="blue speed")
    v_red: float = spec(gt=0, help="red speed")
    sigma_red: float = spec(ge=0, help="red heading noise in blue's problem (rad / sqrt(s))")
    sigma_blue: float = spec(ge=0, help="blue heading noise in red's problem (rad / sqrt(s))")
    controls_blue: tuple[float, ...] = spec(help="blue turn rates (rad/s)")
    controls_red: tuple[float, ...] = spec(help="red turn rates (rad/s)")
    tail: ChaseTailConfig = spec(help="tail sector and collision disc, the same for both")
    penalty: float = spec(1e4, gt=0, help="terminal cost M of the avoidance set")
    avoidance: Literal["none", "once", "iterate"] = spec(
        "iterate", help="none: avoid the collision disc only; once: chapter 4's one pass (Fig. 4.5); "
                        "iterate: chapter 7's AvoidanceSet (Fig. 7.3)")
    max_iterations: int = spec(50, ge=1, help="stop the avoidance iteration after this many passes")
    reach_probability: float = spec(0.5, gt=0, le=1, help="red reaches blue's tail (a finite time in the "
                                    "unsafe-set comparison) from cells whose chain ends there with at least this probability")
    generator: Literal["consistent", "text"] = spec(
        "consistent", help="diffusion sigma^2/2 (consistent) or sigma^2 as (9.17) prints it")

    def validate(self) -> None:
        check_controls("controls_blue", self.controls_blue)
        check_controls("controls_red", self.controls_red)


@dataclass(frozen=True)
class TailchaseConfig:
    """``dubins-nav solve tailchase``: both roles' tables and blue's avoidance set."""

    problem: Literal["tailchase"]
    model: TailchaseModelConfig
    grid: RelativeGridConfig
    solver: SolverConfig = spec(SolverConfig())

    def validate(self) -> None:
        g = self.grid
        check_tail_fits(g, "model.tail.r_min", self.model.tail.r_min, self.model.tail.r_max)
        if g.phi.n != g.alpha.n:
            raise Invalid("grid.alpha", "expected the same angle step as grid.phi: the role swap "
                          "(7.37) maps phi - alpha onto the phi grid")


@dataclass(frozen=True)
class PlanarGridConfig:
    """The (r, phi) grid of the vehicle-point problems (waypoint, obstacle): r from ``r.lo`` to
    ``r.hi`` inclusive (R_min to R_max of (5.21), (8.28)), phi on [-pi, pi)."""

    r: RadialAxisConfig
    phi: AngleAxisConfig


def check_turn_rates(controls: tuple[float, ...] | None, u_max: float) -> None:
    """Optional explicit turn rates: distinct, at most 100, within +-u_max."""
    if controls is None:
        return
    check_controls("controls", controls)
    if max(abs(x) for x in controls) > u_max * (1 + 1e-12):
        raise Invalid("controls", f"expected turn rates within +-u_max = {u_max:g}")


def turn_rates(controls: tuple[float, ...] | None, u_max: float) -> tuple[float, ...]:
    """The control set: the given turn rates, or the bang-zero-bang set [-u_max, 0, u_max]."""
    return controls if controls is not None else (-u_max, 0.0, u_max)


class TurnRateControls:
    """For model configs with ``controls`` (turn rates, or None) and ``u_max``: the check of the
    control set and the turn rates the chain uses (default [-u_max, 0, u_max])."""

    def validate(self) -> None:
        check_turn_rates(self.controls, self.u_max)

    @property
    def turn_rates(self) -> tuple[float, ...]:
        return turn_rates(self.controls, self.u_max)


@dataclass(frozen=True)
class WaypointModelConfig(TurnRateControls):
    """Chapters 5 and 8: reach the disc r_w <= R_min (= grid.r.lo) around a fixed waypoint.

    deterministic (section 5.3): the analytic feedback (5.15)-(5.20) simulated from every cell with
    sample time ``sample_time``; wind (section 8.4): the stochastic problem (8.6)-(8.7), (8.18)."""

    model: Literal["deterministic", "wind"] = spec(help="analytic feedback (5.15) or windy MCA (8.18)")
    v: float = spec(gt=0, help="vehicle speed")
    u_max: float = spec(gt=0, help="largest turn rate (rad/s); rho_min = v / u_max")
    sigma_w: float = spec(0.0, ge=0, help="wind intensity (sqrt(m/s)) of (8.1)-(8.2); wind model only")
    controls: tuple[float, ...] | None = spec(None, help="turn rates of the wind chain (default "
                                                   "[-u_max, 0, u_max])")
    sample_time: float = spec(0.01, gt=0, help="deterministic model: simulation step (s), the control "
                                              "held over each step, exact arcs")
    max_time: float = spec(200.0, gt=0, help="deterministic model: give up a simulation after this long (s)")


@dataclass(frozen=True)
class WaypointConfig:
    """``dubins-nav solve waypoint``: the chapter 5/8 waypoint table (value, control, time)."""

    problem: Literal["waypoint"]
    model: WaypointModelConfig
    grid: PlanarGridConfig
    solver: SolverConfig = spec(SolverConfig())

    def validate(self) -> None:
        m = self.model
        if m.model == "deterministic" and m.sample_time * m.v > 0.5 * self.grid.r.lo:
            raise Invalid("model.sample_time", f"got {m.sample_time:g} s; expected v * sample_time <= "
                          f"grid.r.lo / 2 = {0.5 * self.grid.r.lo:g} so a step cannot jump over the "
                          "target disc")


@dataclass(frozen=True)
class ObstacleModelConfig(TurnRateControls):
    """Chapters 5 and 8: one Brownian obstacle of radius ``d``.

    hazard (section 5.4): H of (5.24), M on r_o <= d, no running cost, H = 0 beyond R_max;
    safe (section 8.5): expected time to the safe configuration (8.32) with M on collision (8.31).
    The relative noise is sqrt(sigma_o^2 + sigma_w^2) (docs/model.md#noises-add-in-variance)."""

    model: Literal["hazard", "safe"] = spec(help="collision hazard (5.24) or safe configuration (8.31)")
    v: float = spec(gt=0, help="vehicle speed")
    u_max: float = spec(gt=0, help="largest turn rate (rad/s)")
    sigma_o: float = spec(ge=0, help="obstacle Brownian intensity (sqrt(m/s)), (5.4)-(5.5), (8.4)-(8.5)")
    d: float = spec(gt=0, help="obstacle radius: collision when r_o <= d (5.8), (8.11)")
    sigma_w: float = spec(0.0, ge=0, help="wind intensity (sqrt(m/s)), chapter 8")
    penalty: float = spec(1e4, gt=0, help="terminal cost M of a collision")
    controls: tuple[float, ...] | None = spec(None, help="turn rates (default [-u_max, 0, u_max])")
    safe_half_angle: float = spec(math.pi / 2, gt=0, le=math.pi,
                                  help="safe model: safe when abs(phi_o) >= this (pi/2 in (8.32))")

    @property
    def sigma(self) -> float:
        """Relative noise intensity: independent noises add in variance (docs/model.md#noises-add-in-variance)."""
        return math.sqrt(self.sigma_o ** 2 + self.sigma_w ** 2)


@dataclass(frozen=True)
class ObstacleConfig:
    """``dubins-nav solve obstacle``: the chapter 5/8 obstacle table."""

    problem: Literal["obstacle"]
    model: ObstacleModelConfig
    grid: PlanarGridConfig
    solver: SolverConfig = spec(SolverConfig())

    def validate(self) -> None:
        g, m = self.grid, self.model
        if m.d < g.r.lo:
            raise Invalid("model.d", f"got {m.d:g}; expected >= grid.r.lo = {g.r.lo:g} (the collision "
                          "disc must hold at least the first row)")
        if m.d >= g.r.hi:
            raise Invalid("model.d", f"got {m.d:g}; expected a radius below grid.r.hi = {g.r.hi:g}")
        if m.model == "hazard" and m.sigma == 0:
            raise Invalid("model.sigma_o", "expected sigma_o > 0 or sigma_w > 0 for the hazard model: "
                          "without noise the chain may circle for ever and H has no unique policy time")


CONFIGS: dict[str, type] = {"inspection": InspectionConfig, "tailchase": TailchaseConfig,
                            "waypoint": WaypointConfig, "obstacle": ObstacleConfig}
# chapters 10 and 11: the schemas live beside their models
from .problems.navigation import NavigationConfig  # noqa: E402
from .problems.tracking import TrackingConfig  # noqa: E402

CONFIGS["navigation"] = NavigationConfig
CONFIGS["tracking"] = TrackingConfig


def load(path: str | Path, sets: list[str] | None = None, problem: str | None = None):
    """Read, override and validate a problem config. Returns (config, effective_yaml_text)."""
    return load_as(path, sets, "problem", CONFIGS, problem)


def load_as(path: str | Path, sets: list[str] | None, kind: str, registry: dict[str, type],
            name: str | None = None):
    """Read ``path``, apply ``--set`` overrides and build the dataclass that ``registry`` gives for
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
        if any(exc.key == k or exc.key.startswith(k + ".") for k in set_keys):
            raise ConfigError(f"{src} (with --set {exc.key})", exc.key, exc.message) from None
        raise
    return cfg, yaml.safe_dump(to_plain(cfg), sort_keys=False)
