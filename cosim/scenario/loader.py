"""Load a scenario YAML file into a validated :class:`Scenario`, with located errors.

Errors name the file, the line and the key path (``components.ctrl.parameters.kp``)
and say what was expected; they are raised as :class:`cosim.errors.UserError`.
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


class _BoundedLoader(yaml.SafeLoader):
    """SafeLoader that refuses deep nesting while composing (the composer recurses)."""

    def __init__(self, text):
        super().__init__(text)
        self._depth = 0
        self.aliases: list = []     # (anchored node, mark of the alias)

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            mark = self.peek_event().start_mark
            node = super().compose_node(parent, index)
            self.aliases.append((node, mark))
            return node
        self._depth += 1
        if self._depth > MAX_DEPTH:
            raise _Refused(f"nested more than {MAX_DEPTH} levels deep",
                           self.peek_event().start_mark)
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def _check_expansion(root, aliases) -> None:
    """Refuse recursive aliases and aliases that expand too deep or too big (located)."""
    memo: dict[int, tuple[int, int]] = {}     # id(node) -> (values, height) when expanded
    busy: set[int] = set()
    alias_at = {id(node): mark for node, mark in aliases}

    def walk(node, depth: int) -> tuple[int, int]:
        key = id(node)
        if key in busy:
            raise _Refused("an alias refers to a node that contains it (recursive)",
                           alias_at.get(key, node.start_mark))
        if key not in memo:
            if depth > MAX_DEPTH:
                raise _Refused(f"aliases nest more than {MAX_DEPTH} levels deep",
                               alias_at.get(key, node.start_mark))
            busy.add(key)
            n, h = 1, 0
            children = ([x for kv in node.value for x in kv] if isinstance(node, yaml.MappingNode)
                        else node.value if isinstance(node, yaml.SequenceNode) else ())
            for child in children:
                cn, ch = walk(child, depth + 1)
                n, h = n + cn, max(h, ch + 1)
                if n > MAX_NODES:
                    raise _Refused(f"aliases expand to more than {MAX_NODES} values; "
                                   "refusing to expand them", alias_at.get(id(child), child.start_mark))
            busy.discard(key)
            memo[key] = (n, h)
        n, h = memo[key]
        if depth + h > MAX_DEPTH:
            raise _Refused(f"aliases nest more than {MAX_DEPTH} levels deep",
                           alias_at.get(key, node.start_mark))
        return n, h

    walk(root, 0)


def _compose(text: str, path: Path) -> tuple[object, dict[tuple, int]]:
    """(data, line of each key path) of a YAML document; depth and aliases bounded."""
    loader = None
    try:
        loader = _BoundedLoader(text)   # the reader already refuses control characters
        node = loader.get_single_node()
        if node is None:
            return None, {}
        _check_expansion(node, loader.aliases)
        lines = _line_map(node)         # before construction: merge keys rewrite the nodes
        return loader.construct_document(node), lines
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        pos = getattr(e, "position", None)      # a ReaderError: a character YAML forbids
        line = mark.line + 1 if mark else text[:pos].count("\n") + 1 if pos is not None else 1
        problem = getattr(e, "problem", None) or str(e)
        raise UserError(f"malformed YAML: {problem}", f"{path}:{line}") from None
    except _Refused as e:
        raise UserError(f"refused YAML: {e}", f"{path}:{e.mark.line + 1}") from None
    except _Duplicate as e:
        raise UserError(str(e), f"{path}:{e.line}") from None
    finally:
        if loader is not None:
            loader.dispose()


def decode(data: bytes, path: str | Path) -> str:
    """Scenario bytes as text: UTF-8 (a BOM is allowed); elsewhere a located error."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data[:e.start].count(b"\n") + 1
        raise UserError(f"not UTF-8 text (byte 0x{data[e.start]:02x} at offset {e.start}); "
                        "save the scenario as UTF-8", f"{path}:{line}") from None


def parse(text: str, path: str | Path = "<scenario>") -> tuple[Scenario, Source]:
    """A scenario from YAML text; ``path`` names it in errors and resolves relative paths."""
    path = Path(path)
    data, lines = _compose(text, path)
    if not isinstance(data, dict):
        raise UserError("a scenario must be a mapping (key: value lines)", f"{path}:1")
    src = Source(path, text, lines)
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as e:
        err = e.errors()[0]
        loc = tuple(x for x in err["loc"] if not (isinstance(x, str) and x in
                                                  ("str", "ConnectionSpec", "bool", "dict[str,any]")))
        msg = err["msg"].removeprefix("Value error, ")
        if err["type"] == "extra_forbidden":
            msg = f"unknown key '{loc[-1]}'"
        elif err["type"] == "missing":
            msg = f"required key '{loc[-1]}' is missing"
        more = f" (and {len(e.errors()) - 1} more problem(s))" if len(e.errors()) > 1 else ""
        raise UserError(msg + more, src.where(*loc)) from None
    return scenario, src


def load(path: str | Path) -> tuple[Scenario, Source]:
    path = Path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise UserError(f"scenario file {path} does not exist") from None
    except OSError as e:
        raise UserError(f"cannot read scenario file {path}: {e.strerror}") from None
    return parse(decode(data, path), path)
