"""Component types by name (libcosim: *models*, i.e. factories of components).

A native component class registers itself with :func:`register`; scenarios then
create instances by type name. Built-in types live in :mod:`cosim.signals` and
:mod:`cosim.models`; they are imported on first look-up so importing cosim stays
cheap.
"""

from __future__ import annotations

import difflib
import importlib
from typing import Any, Callable, Mapping

from .component import Component, ModelDescription

# modules that define built-in component types
BUILTIN_MODULES = ("cosim.signals", "cosim.blocks", "cosim.models", "cosim.delay")

_types: dict[str, type] = {}
_loaded = False


def register(cls: type) -> type:
    """Class decorator: make a :class:`NativeComponent` subclass available by its ``type_name``."""
    name = cls.type_name
    if not name:
        raise TypeError(f"{cls.__name__} has no type_name")
    if name in _types and _types[name] is not cls:
        raise TypeError(f"component type '{name}' registered twice "
                        f"({_types[name].__module__} and {cls.__module__})")
    _types[name] = cls
    return cls


def _load_builtins() -> None:
    global _loaded
    if _loaded:
        return
    _loaded = True
    for mod in BUILTIN_MODULES:
        try:
            importlib.import_module(mod)
        except ModuleNotFoundError as e:  # a module not written yet
            if e.name != mod:
                raise


def types() -> dict[str, type]:
    """All registered component types, by name."""
    _load_builtins()
    return dict(sorted(_types.items()))


def lookup(type_name: str) -> type:
    _load_builtins()
    try:
        return _types[type_name]
    except KeyError:
        close = difflib.get_close_matches(type_name, _types, n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise KeyError(f"unknown component type '{type_name}'{hint} "
                       f"(known: {', '.join(sorted(_types))})") from None


def describe(type_name: str) -> ModelDescription:
    return lookup(type_name).model_description()


def create(type_name: str, name: str, parameters: Mapping[str, Any] | None = None) -> Component:
    """A new component instance of a registered type."""
    return lookup(type_name)(name, parameters or {})
