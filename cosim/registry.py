"""Component types by name (libcosim: *models*, i.e. factories of components).

A native component class registers itself with :func:`register`; scenarios then
create instances by type name. Built-in types live in :mod:`cosim.signals` and
:mod:`cosim.models`; they are imported on first look-up so importing cosim stays
cheap.

User types come from two more places (see docs/components.md):

- installed packages, through entry points of the group ``cosim.components``
  (``name = "package.module:ClassName"``); each is imported on its first look-up;
- a type name ``package.module:ClassName`` for a class that is registered nowhere,
  imported from ``sys.path`` when looked up.

A built-in name always wins over an entry point of the same name.
"""

from __future__ import annotations

import difflib
import importlib
from typing import Any, Callable, Mapping

from .component import Component, ModelDescription

# modules that define built-in component types
BUILTIN_MODULES = ("cosim.signals", "cosim.blocks", "cosim.models", "cosim.delay")

ENTRY_POINT_GROUP = "cosim.components"

_types: dict[str, type] = {}
_providers: dict[str, str] = {}           # type name -> distribution providing it
_entry_points: dict[str, Any] = {}       # not yet loaded: name -> importlib.metadata.EntryPoint
_broken: dict[str, str] = {}             # entry points that cannot be used: name -> why
_from_entry_points: set[str] = set()     # names loaded from entry points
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
    for ep in _component_entry_points():
        if ep.name in _types:            # a built-in name wins
            continue
        other = _entry_points.get(ep.name)
        if other is not None and other.value != ep.value:
            _broken[ep.name] = (f"component type '{ep.name}' is provided twice: by "
                                f"'{_distribution(other)}' ({other.value}) and by "
                                f"'{_distribution(ep)}' ({ep.value})")
        _entry_points.setdefault(ep.name, ep)
    for name in _broken:
        _entry_points.pop(name, None)


def refresh() -> None:
    """Forget the entry-point types and find them again (after a package was installed
    or removed while this process runs)."""
    global _loaded
    importlib.invalidate_caches()
    for name in _from_entry_points:
        _types.pop(name, None)
        _providers.pop(name, None)
    _from_entry_points.clear()
    _entry_points.clear()
    _broken.clear()
    _loaded = False
    _load_builtins()


def _component_entry_points() -> list:
    from importlib.metadata import entry_points
    return list(entry_points(group=ENTRY_POINT_GROUP))


def _distribution(ep) -> str:
    dist = getattr(ep, "dist", None)
    return getattr(dist, "name", None) or ep.value.split(":")[0].split(".")[0]


def _check_class(obj: Any, origin: str) -> type:
    if not (isinstance(obj, type) and issubclass(obj, Component)
            and callable(getattr(obj, "model_description", None))):
        raise KeyError(f"{origin} is {obj!r}, not a component class "
                       "(a subclass of cosim.component.NativeComponent)")
    return obj


def _load_entry_point(name: str) -> type:
    ep = _entry_points.pop(name)
    dist = _distribution(ep)
    origin = f"entry point '{name} = {ep.value}' of package '{dist}'"
    try:
        obj = ep.load()
    except Exception as e:   # a broken plug-in is a located error, not a traceback
        raise KeyError(f"cannot load component type '{name}' from {origin}: "
                       f"{type(e).__name__}: {e}") from None
    cls = _check_class(obj, origin)
    _types[name] = cls
    _providers[name] = dist
    _from_entry_points.add(name)
    return cls


def _import_path(type_name: str) -> type:
    """The class named by ``package.module:ClassName`` (imported, not registered)."""
    module, _, qualname = type_name.partition(":")
    if not module or not qualname:
        raise KeyError(f"component type '{type_name}' must be 'package.module:ClassName'")
    try:
        obj: Any = importlib.import_module(module)
    except Exception as e:
        raise KeyError(f"cannot import module '{module}' for component type '{type_name}': "
                       f"{type(e).__name__}: {e}") from None
    for part in qualname.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise KeyError(f"module '{module}' has no '{qualname}' "
                           f"(component type '{type_name}')") from None
    return _check_class(obj, f"'{type_name}'")


def _package_of(cls: type) -> str:
    from importlib.metadata import packages_distributions
    top = cls.__module__.split(".")[0]
    if top == "cosim":
        return "cosim"
    dists = packages_distributions().get(top)
    return dists[0] if dists else top


def types() -> dict[str, type]:
    """All component types by name: built-in, registered and from entry points
    (a broken entry point is left out here; :func:`broken` names it)."""
    _load_builtins()
    for name in list(_entry_points):
        try:
            _load_entry_point(name)
        except KeyError as e:
            _broken[name] = e.args[0]
    return dict(sorted(_types.items()))


def broken() -> dict[str, str]:
    """Entry points that failed to load in :func:`types`: name -> message."""
    return dict(_broken)


def provider(type_name: str) -> str:
    """The distribution that provides ``type_name`` (``cosim`` for a built-in)."""
    cls = lookup(type_name)
    return _providers.get(type_name) or _package_of(cls)


def lookup(type_name: str) -> type:
    """The component class of ``type_name``: a registered or entry-point name, or
    ``package.module:ClassName``. Raises KeyError with a readable message."""
    _load_builtins()
    if type_name in _types:
        return _types[type_name]
    if type_name in _entry_points:
        return _load_entry_point(type_name)
    if type_name in _broken:
        raise KeyError(_broken[type_name])
    if ":" in type_name:
        return _import_path(type_name)
    known = sorted({*_types, *_entry_points})
    close = difflib.get_close_matches(type_name, known, n=3)
    hint = f"; did you mean {', '.join(close)}?" if close else ""
    raise KeyError(f"unknown component type '{type_name}'{hint} "
                   f"(known: {', '.join(known)}; or give 'package.module:ClassName')") from None


def describe(type_name: str) -> ModelDescription:
    return lookup(type_name).model_description()


def create(type_name: str, name: str, parameters: Mapping[str, Any] | None = None) -> Component:
    """A new component instance of a registered type."""
    return lookup(type_name)(name, parameters or {})
