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


def parse(text: str, path: str | Path = "<scenario>", model=Scenario) -> tuple[Scenario, Source]:
    """Validate YAML ``text`` as ``model`` (default: a scenario)."""
    path = Path(path)
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        line = f":{mark.line + 1}" if mark else ""
        problem = getattr(e, "problem", None) or str(e)
        raise UserError(f"malformed YAML: {problem}", f"{path}{line}") from None
    if not isinstance(data, dict):
        raise UserError("a scenario must be a mapping (key: value lines)", f"{path}:1")
    try:
        lines = _line_map(node) if node is not None else {}
    except _Duplicate as e:
        raise UserError(str(e), f"{path}:{e.line}") from None
    src = Source(path, text, lines)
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


def load(path: str | Path, model=Scenario, what: str = "scenario") -> tuple[Scenario, Source]:
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise UserError(f"{what} file {path} does not exist") from None
    except OSError as e:
        raise UserError(f"cannot read {what} file {path}: {e.strerror}") from None
    return parse(text, path, model)
