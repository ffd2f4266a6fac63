"""Named modules of one kind (the problems of ``solve``, the scenarios of ``simulate``), imported on
demand and checked against what their command needs when the registry first loads them.

A registry lists each name once with its module and its command's help text, so the command line
is generated from it without importing any problem or scenario (``--help`` stays fast). What a
module must provide is a frozen dataclass (``Problem`` in ``problems``, ``Scenario`` in ``sim``):
its fields after ``name``, ``help`` and ``module`` are the module's members of the same name, a
field with a default being optional. Loading a module builds that record or refuses the module
with one ``RegistryError`` naming what is missing, so no caller probes a module for a member.
"""

from __future__ import annotations

import dataclasses
import importlib
import typing
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from types import ModuleType
from typing import Generic, TypeVar

R = TypeVar("R")


class RegistryError(TypeError):
    """A registered module does not provide what its command needs (a programming error)."""


@dataclass(frozen=True)
class Entry:
    """One registered name: ``module`` (dotted path, imported on demand) and ``help`` (its
    command's help text)."""

    name: str
    module: str
    help: str


def check_module(record: type[R], entry: Entry, module: ModuleType, kind: str) -> R:
    """The ``record`` of ``module`` registered as ``entry``, or RegistryError naming the first member
    that is missing or of the wrong kind. Members: the record's fields after (name, help, module);
    ``NAME`` (when the record has it) must be the registered name, ``CONFIG`` a dataclass whose
    ``kind`` field is ``Literal[entry.name]``; other upper-case members are data, the rest callables."""
    where = f"{kind} {entry.name!r} ({entry.module})"
    fields = [f for f in dataclasses.fields(record) if f.name not in ("name", "help", "module")]
    required = [f.name for f in fields if f.default is dataclasses.MISSING]
    values = {}
    for f in fields:
        if not hasattr(module, f.name):
            if f.default is not dataclasses.MISSING:
                values[f.name] = f.default
                continue
            raise RegistryError(f"{where}: missing {f.name}; a {kind} module must provide "
                                f"{', '.join(required)}")
        value = getattr(module, f.name)
        if not f.name.isupper() and not callable(value):  # NAME, CONFIG, OUTCOMES are data
            raise RegistryError(f"{where}: {f.name} is a {type(value).__name__}; expected a function")
        values[f.name] = value
    if "NAME" in values and values["NAME"] != entry.name:
        raise RegistryError(f"{where}: NAME is {values['NAME']!r}; expected {entry.name!r}")
    config = values.get("CONFIG")
    if config is not None:
        if not (isinstance(config, type) and dataclasses.is_dataclass(config)):
            raise RegistryError(f"{where}: CONFIG is {config!r}; expected its config dataclass")
        hint = typing.get_type_hints(config).get(kind)
        if typing.get_origin(hint) is not typing.Literal or typing.get_args(hint) != (entry.name,):
            raise RegistryError(f"{where}: CONFIG {config.__name__} must have the field "
                                f"{kind}: Literal[{entry.name!r}] (got {hint!r})")
    return record(name=entry.name, help=entry.help, module=module, **values)


class _Configs(Mapping):
    """name -> config class, importing only the module of the name looked up (for ``load_as``)."""

    def __init__(self, registry: Registry):
        self._registry = registry

    def __getitem__(self, name: str) -> type:
        return self._registry.get(name).CONFIG

    def __contains__(self, name: object) -> bool:
        return name in self._registry

    def __iter__(self) -> Iterator[str]:
        return iter(self._registry)

    def __len__(self) -> int:
        return len(self._registry)


class Registry(Generic[R]):
    """The modules of one ``kind`` ("problem", "scenario"), each described by ``record``."""

    def __init__(self, kind: str, record: type[R], package: str):
        self.kind, self.record, self.package = kind, record, package
        self._entries: dict[str, Entry] = {}
        self._loaded: dict[str, R] = {}
        self.configs: Mapping[str, type] = _Configs(self)

    def register(self, name: str, help: str, module: str | None = None) -> None:
        """List ``name`` (module ``<package>.<name>`` unless given) with its command's help text."""
        if name in self._entries:
            raise RegistryError(f"{self.kind} {name!r} is registered twice")
        self._entries[name] = Entry(name, module or f"{self.package}.{name}", " ".join(help.split()))

    def entries(self) -> list[Entry]:
        return list(self._entries.values())

    def get(self, name: str) -> R:
        """The checked record of ``name`` (KeyError if not registered); imports its module once."""
        if name not in self._loaded:
            entry = self._entries[name]
            self._loaded[name] = check_module(self.record, entry, importlib.import_module(entry.module),
                                              self.kind)
        return self._loaded[name]

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)
