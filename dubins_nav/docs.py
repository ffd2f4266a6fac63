"""The key tables of ``configs/README.md``, generated from the schemas' ``spec(help=...)`` texts.

``python -m dubins_nav.docs`` rewrites the tables in place; ``python -m dubins_nav.docs --check``
exits 1 (naming the stale tables) when the file differs from what the schemas give. Only the text
between a begin marker and the next end marker is generated, so the hand-written paragraphs
around the tables stay as written:

    <!-- generated from the schema: problem inspection -->
    ...
    <!-- end of generated table -->

Every registered problem and scenario, and ``solver``, must have its marker pair.
"""

from __future__ import annotations

import dataclasses
import math
import re
import sys
import types
import typing
from pathlib import Path
from typing import Literal

from .config import SolverConfig, yaml_key

README = Path(__file__).resolve().parent.parent / "configs" / "README.md"
BEGIN = "<!-- generated from the schema: {} -->"
END = "<!-- end of generated table -->"
_BEGIN_RE = re.compile(r"<!-- generated from the schema: (.+?) -->")


def _inner(tp):
    """``(type, optional)``: ``X | None`` as ``(X, True)``."""
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        return args[0], True
    return tp, False


def _number(x: float) -> str:
    return "pi" if math.isclose(x, math.pi) else f"{x:g}"


def _bounds(meta) -> str:
    parts = [f"{sym} {_number(meta[k])}" for k, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<="))
             if meta.get(k) is not None]
    return " " + ", ".join(parts) if parts else ""


def _type_text(tp, meta) -> str:
    tp, optional = _inner(tp)
    origin = typing.get_origin(tp)
    if origin is Literal:
        text = ", ".join(f"`{a}`" for a in typing.get_args(tp))
    elif origin is tuple:
        item, _ = _inner(typing.get_args(tp)[0])
        text = ("list of mappings" if dataclasses.is_dataclass(item)
                else f"list of {_type_text(item, {}).replace('number', 'numbers').replace('string', 'strings')}"
                + (f", each{_bounds(meta)}" if _bounds(meta) else ""))
    elif dataclasses.is_dataclass(tp):
        text = "mapping"
    else:
        text = {float: "number", int: "integer", bool: "`true`, `false`", str: "string"}.get(tp, str(tp))
        text += _bounds(meta)
    return text + (" or null" if optional else "")


def _value_text(v) -> str:
    if v is None:
        return "`null`"
    if isinstance(v, bool):
        return f"`{str(v).lower()}`"
    if isinstance(v, float):
        return f"`{_number(v)}`"
    if isinstance(v, tuple):
        return "`[" + ", ".join(_value_text(x).strip("`") for x in v) + "]`"
    return f"`{v}`"


def _default(f, parent=None):
    """The default of field ``f``: its value in ``parent`` (the enclosing section's default
    instance) when there is one, else the field's own default; MISSING when required."""
    if parent is not None:
        return getattr(parent, f.name)
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return dataclasses.MISSING


def _default_text(f, parent=None) -> str:
    d = _default(f, parent)
    if d is dataclasses.MISSING:
        return "required"
    if dataclasses.is_dataclass(d):
        plain = type(d)()
        changed = [f"{yaml_key(g)}: {_value_text(getattr(d, g.name)).strip('`')}" for g in dataclasses.fields(d)
                   if getattr(d, g.name) != getattr(plain, g.name)]
        return f"`{{{', '.join(changed)}}}`" if changed else "see below"
    return _value_text(d)


def _cell(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|")


def rows(cls, prefix: str = "", skip: tuple[str, ...] = (), parent=None) -> list[tuple[str, str, str, str]]:
    """(key, type, default, meaning) of every key of dataclass ``cls``, nested sections flattened
    into dotted keys (a list of mappings as ``key[].sub``); ``solver`` refers to its own table.
    ``parent``: the section's default instance, which gives its keys' defaults."""
    hints = typing.get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        if not f.init or f.name in skip:
            continue
        key = f"{prefix}{yaml_key(f)}"
        tp, _ = _inner(hints[f.name])
        help_ = f.metadata.get("help", "")
        if tp is SolverConfig:
            out.append((key, "mapping", _default_text(f, parent), help_ or "how to solve: the `solver` table"))
            continue
        if dataclasses.is_dataclass(tp):
            default = _default(f, parent)
            if default is dataclasses.MISSING or default is None:
                if help_ or default is None:
                    out.append((key, _type_text(hints[f.name], f.metadata), _default_text(f, parent),
                                help_ or (tp.__doc__ or "").split("\n")[0]))
                out += rows(tp, key + ".")
            else:  # a section with a default: its keys show the defaults it holds
                out.append((key, _type_text(hints[f.name], f.metadata), "see below",
                            help_ or (tp.__doc__ or "").split("\n")[0]))
                out += rows(tp, key + ".", parent=default)
            continue
        out.append((key, _type_text(hints[f.name], f.metadata), _default_text(f, parent), help_))
        item = typing.get_args(tp)[0] if typing.get_origin(tp) is tuple else None
        item = _inner(item)[0] if item is not None else None
        if item is not None and dataclasses.is_dataclass(item):
            out += rows(item, key + "[].")
    return out


def table(cls, skip: tuple[str, ...] = ()) -> str:
    """The markdown key table of dataclass ``cls``."""
    lines = ["| key | type | default | meaning |", "| --- | --- | --- | --- |"]
    lines += [f"| `{k}` | {_cell(t)} | {_cell(d)} | {_cell(m)} |" for k, t, d, m in rows(cls, skip=skip)]
    return "\n".join(lines)


def tables() -> dict[str, str]:
    """Marker name -> generated table, for ``solver`` and every registered problem and scenario."""
    from .problems import PROBLEMS
    from .sim import SCENARIOS

    out = {"solver": table(SolverConfig)}
    for name in PROBLEMS:
        out[f"problem {name}"] = table(PROBLEMS.get(name).CONFIG, skip=("problem",))
    for name in SCENARIOS:
        out[f"scenario {name}"] = table(SCENARIOS.get(name).CONFIG, skip=("scenario",))
    return out


def render(text: str) -> str:
    """``text`` (the README) with every generated table replaced; ValueError naming a missing or
    unknown marker."""
    want = tables()
    seen = set()
    parts, pos = [], 0
    for m in _BEGIN_RE.finditer(text):
        name = m.group(1)
        if name not in want:
            raise ValueError(f"{README.name}: marker for {name!r}, which no schema has")
        end = text.find(END, m.end())
        if end < 0:
            raise ValueError(f"{README.name}: no {END!r} after the marker of {name!r}")
        parts += [text[pos:m.end()], "\n", want[name], "\n"]
        pos = end
        seen.add(name)
    missing = [n for n in want if n not in seen]
    if missing:
        raise ValueError(f"{README.name}: no generated table for {', '.join(missing)}; add the markers "
                         f"{BEGIN.format(missing[0])} and {END}")
    return "".join(parts) + text[pos:]


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    text = README.read_text()
    new = render(text)
    if "--check" in argv:
        if new != text:
            print(f"{README}: the key tables differ from the schemas; run python -m dubins_nav.docs", file=sys.stderr)
            return 1
        return 0
    if new != text:
        README.write_text(new)
        print(f"wrote {README}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
