"""Load a scenario YAML file into a validated :class:`Scenario`, with located errors.

Errors name the file, the line and the key path (``components.ctrl.parameters.kp``)
and say what was expected; they are raised as :class:`cosim.errors.UserError`.
Hostile files are refused, located, before they cost time or memory: bytes that
are not UTF-8, nesting deeper than MAX_DEPTH, recursive aliases and aliases
expanding beyond MAX_NODES values (checked on the node graph, never expanded).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml
from pydantic import ValidationError

from ..errors import UserError
from .schema import Scenario


@dataclass
class Source:
    """Where a scenario came from: its path, text and the line of each key path."""

    path: Path
    text: str
    lines: dict[tuple, int]

    def where(self, *keys) -> str:
        """``file:line: a.b.c`` for the deepest known prefix of ``keys``."""
        keys = tuple(keys)
        for n in range(len(keys), -1, -1):
            if keys[:n] in self.lines:
                line = self.lines[keys[:n]]
                break
        else:
            line = 1
        dotted = ".".join(f"[{k}]" if isinstance(k, int) else str(k) for k in keys).replace(".[", "[")
        return f"{self.path}:{line}" + (f": {dotted}" if dotted else "")


class _Duplicate(Exception):
    def __init__(self, message: str, line: int):
        super().__init__(message)
        self.line = line


def _line_map(node, prefix=(), out=None) -> dict[tuple, int]:
    out = {} if out is None else out
    out.setdefault(prefix, node.start_mark.line + 1)
    if isinstance(node, yaml.MappingNode):
        seen: dict = {}
        for k, v in node.value:
            if not isinstance(k, yaml.ScalarNode):
                continue    # a list or mapping as a key: construction refuses it, located
            key = k.value
            if key in seen:
                dotted = ".".join(str(x) for x in prefix + (key,))
                raise _Duplicate(f"key '{dotted}' given twice (first on line {seen[key]})",
                                 k.start_mark.line + 1)
            seen[key] = k.start_mark.line + 1
            out[prefix + (key,)] = k.start_mark.line + 1
            _line_map(v, prefix + (key,), out)
            out[prefix + (key,)] = k.start_mark.line + 1
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            _line_map(v, prefix + (i,), out)
    return out


MAX_DEPTH = 64          # nesting levels of mappings and sequences, aliases expanded
MAX_NODES = 200_000     # YAML values after alias expansion (a few hundred bytes of nested
                        # aliases expand to gigabytes: refused, never expanded)


class _Refused(Exception):
    """YAML that is well formed but refused (too deep, recursive, aliases too big)."""

    def __init__(self, message: str, mark):
        super().__init__(message)
        self.mark = mark


_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)    # libyaml when installed


def _scan(text: str) -> dict[tuple, object]:
    """Refuse nesting deeper than MAX_DEPTH from the event stream, before composing
    (the composer recurses); returns {(line, column) of an anchored node: mark of its
    first alias}, to locate alias problems."""
    depth, anchored, alias_at = 0, {}, {}
    for ev in yaml.parse(text, Loader=_LOADER):
        if isinstance(ev, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            depth += 1
            if depth > MAX_DEPTH:
                raise _Refused(f"nested more than {MAX_DEPTH} levels deep", ev.start_mark)
        elif isinstance(ev, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            depth -= 1
        if isinstance(ev, yaml.AliasEvent):
            if ev.anchor in anchored:
                alias_at.setdefault(anchored[ev.anchor], ev.start_mark)
        elif getattr(ev, "anchor", None) is not None:
            anchored[ev.anchor] = (ev.start_mark.line, ev.start_mark.column)
    return alias_at


def _check_expansion(root, alias_marks: dict) -> None:
    """Refuse recursive aliases and aliases that expand too deep or too big (located)."""
    memo: dict[int, tuple[int, int]] = {}     # id(node) -> (values, height) when expanded
    busy: set[int] = set()

    def mark_of(node):      # the first alias to an anchored node, else the node itself
        return alias_marks.get((node.start_mark.line, node.start_mark.column), node.start_mark)

    def walk(node, depth: int) -> tuple[int, int]:
        key = id(node)
        if key in busy:
            raise _Refused("an alias refers to a node that contains it (recursive)",
                           mark_of(node))
        if key not in memo:
            if depth > MAX_DEPTH:
                raise _Refused(f"aliases nest more than {MAX_DEPTH} levels deep", mark_of(node))
            busy.add(key)
            n, h = 1, 0
            children = ([x for kv in node.value for x in kv] if isinstance(node, yaml.MappingNode)
                        else node.value if isinstance(node, yaml.SequenceNode) else ())
            for child in children:
                cn, ch = walk(child, depth + 1)
                n, h = n + cn, max(h, ch + 1)
                if n > MAX_NODES:
                    raise _Refused(f"aliases expand to more than {MAX_NODES} values; refusing "
                                   "to expand them" if alias_marks else f"more than {MAX_NODES} "
                                   "values; put large tables in a data file", mark_of(child))
            busy.discard(key)
            memo[key] = (n, h)
        n, h = memo[key]
        if depth + h > MAX_DEPTH:
            raise _Refused(f"aliases nest more than {MAX_DEPTH} levels deep", mark_of(node))
        return n, h

    walk(root, 0)


def _unconstructible(loader, root):
    """The first scalar node under ``root`` that the constructor cannot turn into a value."""
    stack = [root]
    while stack:
        node = stack.pop()
        if isinstance(node, yaml.ScalarNode):
            try:
                loader.construct_object(node)
            except (ValueError, TypeError, OverflowError, yaml.YAMLError):
                return node
        elif isinstance(node, yaml.MappingNode):
            stack += [x for kv in reversed(node.value) for x in reversed(kv)]
        else:
            stack += reversed(node.value)
    return root


def _compose(text: str, path: Path) -> tuple[object, dict[tuple, int]]:
    """(data, line of each key path) of a YAML document; depth and aliases bounded."""
    loader = None
    try:
        alias_marks = _scan(text)
        loader = _LOADER(text)
        node = loader.get_single_node()
        if node is None:
            return None, {}
        _check_expansion(node, alias_marks)
        lines = _line_map(node)         # before construction: merge keys rewrite the nodes
        try:
            return loader.construct_document(node), lines
        except (ValueError, TypeError, OverflowError) as e:    # '!!int 12x', '2001-13-01'
            bad = _unconstructible(_LOADER(""), node)
            raise _Refused(f"cannot read value {bad.value!r}: {e}", bad.start_mark) from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        pos = getattr(e, "position", None)      # a ReaderError: a character YAML forbids
        line = mark.line + 1 if mark else text[:pos].count("\n") + 1 if pos is not None else 1
        problem = getattr(e, "problem", None) or str(e)
        raise UserError(f"malformed YAML: {problem}", f"{path}:{line}") from None
    except UnicodeError:    # lone surrogates: only from text handed to parse() directly
        k = next((i for i, ch in enumerate(text) if 0xD800 <= ord(ch) <= 0xDFFF), len(text))
        raise UserError("malformed YAML: not valid Unicode text", f"{path}:"
                        f"{text[:k].count(chr(10)) + 1}") from None
    except _Refused as e:
        raise UserError(f"refused YAML: {e}", f"{path}:{e.mark.line + 1}") from None
    except _Duplicate as e:
        raise UserError(str(e), f"{path}:{e.line}") from None
    finally:
        if loader is not None:
            loader.dispose()


def decode(data: bytes, path: str | Path) -> str:
    """File bytes as text: UTF-8 (a BOM is allowed); elsewhere a located error."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data[:e.start].count(b"\n") + 1
        raise UserError(f"not UTF-8 text (byte 0x{data[e.start]:02x} at offset {e.start}); "
                        "save the file as UTF-8", f"{path}:{line}") from None


def parse(text: str, path: str | Path = "<scenario>", model=Scenario,
          lines: dict[tuple, int] | None = None) -> tuple[Scenario, Source]:
    """A scenario (or another ``model``) from YAML text; ``path`` names it in errors and
    resolves relative paths. ``lines``: the lines errors name (a system file's own,
    rather than those of the YAML made from it)."""
    path = Path(path)
    data, yaml_lines = _compose(text, path)
    lines = yaml_lines if lines is None else lines
    if not isinstance(data, dict):
        raise UserError("a scenario must be a mapping (key: value lines)", f"{path}:1")
    src = Source(path, text, lines)
    if model is Scenario and "system" in data:
        data = with_system(data, src)
    try:
        scenario = model.model_validate(data)
    except ValidationError as e:
        raise validation_error(e, src) from None
    return scenario, src


def validation_error(e: ValidationError, src: Source, prefix: tuple = ()) -> UserError:
    """The first problem of a pydantic error as a UserError located in ``src``
    (``prefix``: the key path of the mapping that was validated)."""
    err = e.errors()[0]
    loc = tuple(x for x in err["loc"] if not (isinstance(x, str) and x in
                                              ("str", "ConnectionSpec", "bool", "dict[str,any]")))
    msg = err["msg"].removeprefix("Value error, ")
    if err["type"] == "extra_forbidden":
        msg = f"unknown key '{loc[-1]}'"
    elif err["type"] == "missing":
        msg = f"required key '{loc[-1]}' is missing"
    more = f" (and {len(e.errors()) - 1} more problem(s))" if len(e.errors()) > 1 else ""
    return UserError(msg + more, src.where(*prefix, *loc))


SYSTEM_SUFFIXES = (".ssd", ".ssp", ".xml")   # SSP (cosim.ssp), OSP-IS (cosim.osp) systems


def system_data(path: Path) -> tuple[dict, dict]:
    """Scenario data of a system file: SSP (.ssd/.ssp) or OspSystemStructure (.xml), and
    what it lacks: {"stop"|"base_step": (message, where)}."""
    if path.suffix.lower() == ".xml":
        from ..osp import scenario_data
    else:
        from ..ssp import scenario_data
    data = scenario_data(path)
    return data, data.pop("missing", {})


OPTIONS = {"stop": "--stop", "base_step": "--step"}     # what the command line may add


def with_system(data: dict, src: Source) -> dict:
    """Scenario ``data`` with its ``system: FILE.ssd|.ssp`` entry expanded: the system's
    components and connections (after the YAML's own), and its start, stop, step and
    algorithm unless the YAML gives them."""
    ref = data.pop("system")
    where = src.where("system")
    if not isinstance(ref, str) or Path(ref).suffix.lower() not in SYSTEM_SUFFIXES:
        raise UserError(f"give the path of an .ssd, .ssp or OspSystemStructure.xml file, "
                        f"got {ref!r}", where)
    file = Path(ref) if Path(ref).is_absolute() else src.path.parent / ref
    if not file.exists():
        raise UserError(f"system file {file} does not exist", where)
    try:
        system, missing = system_data(file)
    except UserError as e:
        raise UserError(e.message, e.where or where) from None
    system.pop("lines")
    for key, (message, at) in missing.items():
        if key not in data:
            raise UserError(f"{message}, or give '{key}:' in the scenario", at)
    merged = {**{k: system[k] for k in ("description", "start", "stop", "base_step",
                                        "algorithm", "extrapolation", "order",
                                        "init_iterations") if k in system}, **data}
    own = data.get("components") or {}
    if isinstance(own, dict):
        for name in own:
            if name in system["components"]:
                raise UserError(f"component '{name}' is already in the system {ref}",
                                src.where("components", name))
        merged["components"] = {**own, **system["components"]}
    own = data.get("connections") or []
    if isinstance(own, list):
        merged["connections"] = own + system["connections"]
    return merged


def load(path: str | Path, model=Scenario, what: str = "scenario",
         stop: float | None = None, step: float | None = None) -> tuple[Scenario, Source]:
    """The scenario at ``path`` (YAML or a system file). ``stop``, ``step`` (s): the
    stop time and base step of a system file (``cosim run X.ssd --stop T --step H``),
    over the file's own."""
    path = Path(path)
    given = {k: v for k, v in (("stop", stop), ("base_step", step)) if v is not None}
    if model is Scenario and path.suffix.lower() in SYSTEM_SUFFIXES:
        data, missing = system_data(path)
        start = data.get("start", 0.0)
        if "stop" in given and isinstance(start, (int, float)) and given["stop"] <= start:
            raise UserError(f"stop ({given['stop']:g} s) must be after the system's start "
                            f"({start:g} s)", OPTIONS["stop"])
        data.update(given)
        for key, (message, at) in missing.items():
            if key not in data:
                raise UserError(f"{message}, or run it with {OPTIONS[key]} "
                                f"{'T' if key == 'stop' else 'H'}", at)
        lines = data.pop("lines")
        return parse(yaml.safe_dump(data, sort_keys=False), path, model, lines)
    if given:
        raise UserError("--stop and --step are for system files (.ssd, .ssp, "
                        "OspSystemStructure.xml); a scenario sets stop: and base_step:",
                        OPTIONS[next(iter(given))])
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise UserError(f"{what} file {path} does not exist") from None
    except OSError as e:
        raise UserError(f"cannot read {what} file {path}: {e.strerror}") from None
    return parse(decode(data, path), path, model)
