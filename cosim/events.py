"""Scenario events (libcosim: *manipulators*): change a parameter or input during a run.

An event fires once, at a time (``at``, s) or when a condition on a variable
first becomes true (``when="vessel.z > 0.1"``), and then sets, adds to, or
ramps its target over ``duration`` seconds. Events apply at the start of a
macro step, before any component steps. The target must be a parameter or an
unconnected input (a connected input is overwritten by its connection every
step, so changing it would silently do nothing).
"""

from __future__ import annotations

import math
import operator
import re
from dataclasses import dataclass, field

from .component import Causality, Variability, VarType
from .errors import UserError
from .timebase import to_ns

ACTIONS = ("set", "add", "ramp")
_OPS = {">": operator.gt, "<": operator.lt, ">=": operator.ge, "<=": operator.le,
        "==": operator.eq, "!=": operator.ne}
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_COND = re.compile(rf"^\s*([A-Za-z_]\w*\.[\w.]+)\s*(>=|<=|==|!=|>|<)\s*({_NUMBER})\s*$")


def parse_condition(text: str) -> tuple[str, str, float]:
    """``"a.y > 0.1"`` -> ``("a.y", ">", 0.1)``."""
    m = _COND.match(text)
    if not m or not math.isfinite(float(m.group(3))):
        raise UserError(f"condition '{text}' is not of the form 'component.variable OP number' "
                        f"(a finite decimal number) with OP one of {', '.join(_OPS)}")
    return m.group(1), m.group(2), float(m.group(3))


@dataclass
class Event:
    target: str                     # "comp.var"
    action: str                     # set | add | ramp
    value: float
    at: float | None = None         # s
    when: str | None = None         # condition
    duration: float = 0.0           # s, for ramp
    fired_at: float | None = field(default=None, init=False)

    def __post_init__(self) -> None:
        if self.action not in ACTIONS:
            raise UserError(f"event action '{self.action}' unknown, expected one of {', '.join(ACTIONS)}")
        if (self.at is None) == (self.when is None):
            raise UserError(f"event on {self.target}: give exactly one of 'at' or 'when'")
        if self.action == "ramp" and not self.duration > 0:
            raise UserError(f"ramp on {self.target} needs duration > 0 s")
        self._cond = parse_condition(self.when) if self.when is not None else None

    def __str__(self) -> str:
        trig = f"at {self.at} s" if self.at is not None else f"when {self.when}"
        return f"{self.action} {self.target} {self.value} {trig}"

    def bind(self, system) -> None:
        comp_name, var = system.variable(self.target)
        if var.type != VarType.REAL:    # set/add/ramp are Real arithmetic
            raise UserError(f"event target {self.target} is {var.type.value}; events change "
                            "Real variables")
        if var.causality not in (Causality.PARAMETER, Causality.INPUT):
            raise UserError(f"event target {self.target} is {var.causality.value}; "
                            "events change parameters or inputs")
        if var.causality == Causality.PARAMETER and var.variability not in (
                Variability.TUNABLE, Variability.FIXED):
            raise UserError(f"event target {self.target} is a constant")
        src = system.source_of(comp_name, var.name)
        if src is not None:
            raise UserError(f"event target {self.target} is connected from "
                            f"{src.src}.{src.src_var.name}; an event cannot change it")
        self._comp = system.component(comp_name)
        self._vr = [var.vr]
        if self._cond:
            cname, cvar = system.variable(self._cond[0])
            if cvar.type == VarType.STRING:
                raise UserError(f"condition '{self.when}': {self._cond[0]} is a String variable; "
                                "a condition compares a number")
            self._cget = system.component(cname)._getter(cvar.type)   # vrs are per type
            self._cvr = [cvar.vr]
        self._at_ns = None if self.at is None else to_ns(self.at)
        self._start_ns = None

    def _triggered(self, t_ns: int) -> bool:
        if self._at_ns is not None:
            return t_ns >= self._at_ns
        _, op, x = self._cond
        return _OPS[op](float(self._cget(self._cvr)[0]), x)

    def quiet_until(self) -> float:
        """Time (ns) before which :meth:`apply` changes nothing, as things stand: the
        trigger time of an ``at`` event not fired, ``math.inf`` once done, 0 (any step)
        for a condition not yet true or a ramp under way."""
        if self._start_ns is None:
            return 0 if self._at_ns is None else self._at_ns
        return math.inf if self._done else 0

    def apply(self, t_ns: int) -> None:
        if self._start_ns is None:
            if not self._triggered(t_ns):
                return
            self._start_ns = t_ns
            self.fired_at = t_ns / 1e9
            self._v0 = self._comp.get_real(self._vr)[0]
            self._done = False
        if self._done:
            return
        if self.action == "set":
            v, self._done = self.value, True
        elif self.action == "add":
            v, self._done = self._v0 + self.value, True
        else:
            frac = min(1.0, (t_ns - self._start_ns) / 1e9 / self.duration)
            v = self._v0 + (self.value - self._v0) * frac
            self._done = frac >= 1.0
        self._comp.set_real(self._vr, [v])
