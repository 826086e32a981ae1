"""The component interface every simulator presents to the master.

It mirrors FMI 2/3 co-simulation: a component is created with parameters, set up
for an experiment, initialized, stepped with ``do_step(t, dt)`` (floats, seconds)
and terminated. Values are read and written in batches by value reference (vr).
Native Python components, FMUs (:mod:`cosim.fmi`) and remote components
(:mod:`cosim.bus`) all subclass :class:`Component`; the master cannot tell them
apart.

Variable metadata are plain data classes (:class:`Variable`,
:class:`ModelDescription`), as in FMPy.
"""

from __future__ import annotations

import copy
import difflib
import enum
import inspect
import operator
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping, Sequence


class Causality(str, enum.Enum):
    PARAMETER = "parameter"
    CALCULATED_PARAMETER = "calculatedParameter"
    INPUT = "input"
    OUTPUT = "output"
    LOCAL = "local"
    INDEPENDENT = "independent"


class Variability(str, enum.Enum):
    CONSTANT = "constant"
    FIXED = "fixed"
    TUNABLE = "tunable"
    DISCRETE = "discrete"
    CONTINUOUS = "continuous"


class VarType(str, enum.Enum):
    REAL = "Real"
    INTEGER = "Integer"
    BOOLEAN = "Boolean"
    STRING = "String"


@dataclass(frozen=True)
class Variable:
    """One scalar variable of a component.

    ``depends_on`` lists, for an output, the inputs it depends on *directly*
    (feed-through within one communication point). ``None`` means unknown, which
    the master treats as "depends on every input" (the FMI default); native
    components declare it (default: no feed-through).
    """

    name: str
    causality: Causality = Causality.LOCAL
    variability: Variability = Variability.CONTINUOUS
    type: VarType = VarType.REAL
    unit: str = ""
    start: Any = None
    description: str = ""
    min: float | None = None
    max: float | None = None
    vr: int = -1
    depends_on: tuple[str, ...] | None = ()


def Real(name: str, causality: Causality | str = Causality.LOCAL, start: float | None = 0.0,
         unit: str = "", description: str = "", variability: Variability | str | None = None,
         min: float | None = None, max: float | None = None,
         depends_on: Iterable[str] | None = ()) -> Variable:
    """Declare a Real variable (helper for native components)."""
    causality = Causality(causality)
    if variability is None:
        variability = (Variability.FIXED if causality == Causality.PARAMETER
                       else Variability.CONTINUOUS)
    return Variable(name=name, causality=causality, variability=Variability(variability),
                    type=VarType.REAL, unit=unit, start=start, description=description,
                    min=min, max=max,
                    depends_on=None if depends_on is None else tuple(depends_on))


def Integer(name: str, causality: Causality | str = Causality.PARAMETER, start: int = 0,
            description: str = "", unit: str = "") -> Variable:
    causality = Causality(causality)
    var = Variability.FIXED if causality == Causality.PARAMETER else Variability.DISCRETE
    return Variable(name=name, causality=causality, variability=var, type=VarType.INTEGER,
                    start=start, description=description, unit=unit)


def Boolean(name: str, causality: Causality | str = Causality.PARAMETER, start: bool = False,
            description: str = "") -> Variable:
    causality = Causality(causality)
    var = Variability.FIXED if causality == Causality.PARAMETER else Variability.DISCRETE
    return Variable(name=name, causality=causality, variability=var, type=VarType.BOOLEAN,
                    start=start, description=description)


def String(name: str, causality: Causality | str = Causality.PARAMETER, start: str = "",
           description: str = "") -> Variable:
    return Variable(name=name, causality=Causality(causality), variability=Variability.FIXED,
                    type=VarType.STRING, start=start, description=description)


@dataclass
class ModelDescription:
    """What a component type offers: its variables and capabilities."""

    type_name: str
    variables: list[Variable]
    description: str = ""
    can_get_and_set_state: bool = False
    default_step: float | None = None
    by_name: dict[str, Variable] = field(init=False, repr=False)
    by_vr: dict[int, Variable] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.by_name = {v.name: v for v in self.variables}
        self.by_vr = {v.vr: v for v in self.variables}

    def variable(self, name: str) -> Variable:
        """The variable called ``name``; KeyError with a suggestion otherwise."""
        try:
            return self.by_name[name]
        except KeyError:
            close = difflib.get_close_matches(name, self.by_name, n=3)
            hint = f" (did you mean {', '.join(close)}?)" if close else ""
            raise KeyError(f"'{self.type_name}' has no variable '{name}'{hint}; "
                           f"it has: {', '.join(self.by_name)}") from None

    def of_causality(self, *causalities: Causality) -> list[Variable]:
        return [v for v in self.variables if v.causality in causalities]

    @property
    def inputs(self) -> list[Variable]:
        return self.of_causality(Causality.INPUT)

    @property
    def outputs(self) -> list[Variable]:
        return self.of_causality(Causality.OUTPUT)

    @property
    def parameters(self) -> list[Variable]:
        return self.of_causality(Causality.PARAMETER)


class ComponentError(RuntimeError):
    """A component failed; names the component, its type and the simulation time (s)."""

    def __init__(self, message: str, component: str | None = None, time: float | None = None):
        self.message = message
        self.component = component
        self.time = time
        where = []
        if component:
            where.append(f"component '{component}'")
        if time is not None:
            where.append(f"t = {time:.9g} s")
        super().__init__(f"{', '.join(where)}: {message}" if where else message)


class Component:
    """Abstract FMI-style co-simulation component (libcosim: *slave*).

    Lifecycle: ``setup_experiment`` -> ``enter_initialization_mode`` -> (set/get)
    -> ``exit_initialization_mode`` -> ``do_step`` ... -> ``terminate``.
    ``do_step(t, dt)`` advances from ``t`` to ``t + dt`` (seconds) holding the
    inputs set before the call; outputs read afterwards belong to ``t + dt``.
    """

    name: str
    description: ModelDescription
    #: True when outputs with direct feed-through reflect inputs as soon as they are
    #: set, before ``do_step`` (FMI: get after set); False when they are computed in
    #: ``do_step`` (native components). Where a sampled component's feed-through
    #: outputs are read (docs/design.md, "Sampled-data components").
    feedthrough_at_inputs: bool = False

    # lifecycle -----------------------------------------------------------
    def setup_experiment(self, start: float = 0.0, stop: float | None = None,
                         tolerance: float | None = None) -> None:
        pass

    def enter_initialization_mode(self) -> None:
        pass

    def exit_initialization_mode(self) -> None:
        pass

    def prepare_step(self, dt: float) -> None:
        """Hint after ``exit_initialization_mode``: ``do_step`` will take steps of ``dt`` [s].

        A component may precompute for that step size here (a real-time run must not
        spend its first deadlines on it); the default does nothing.
        """

    def do_step(self, t: float, dt: float) -> None:
        raise NotImplementedError

    def terminate(self) -> None:
        pass

    def enter_safe_state(self) -> None:
        """Drive outputs to their safe values (a stopped run calls this before terminate).

        For hardware behind a proxy this is where motors are commanded to rest; the
        default does nothing.
        """

    def free(self) -> None:
        pass

    # values, batched by value reference ---------------------------------
    def get_real(self, vrs: Sequence[int]) -> list[float]:
        raise NotImplementedError

    def set_real(self, vrs: Sequence[int], values: Sequence[float]) -> None:
        raise NotImplementedError

    def get_integer(self, vrs: Sequence[int]) -> list[int]:
        raise NotImplementedError

    def set_integer(self, vrs: Sequence[int], values: Sequence[int]) -> None:
        raise NotImplementedError

    def get_boolean(self, vrs: Sequence[int]) -> list[bool]:
        raise NotImplementedError

    def set_boolean(self, vrs: Sequence[int], values: Sequence[bool]) -> None:
        raise NotImplementedError

    def get_string(self, vrs: Sequence[int]) -> list[str]:
        raise NotImplementedError

    def set_string(self, vrs: Sequence[int], values: Sequence[str]) -> None:
        raise NotImplementedError

    # prepared batched access (the master's hot loop) --------------------
    def reader(self, vtype: VarType, vrs: Sequence[int]):
        """A function ``() -> values`` of the variables ``vrs`` (after initialization).

        The default calls ``get_<type>(vrs)``; subclasses may return something
        faster (precomputed FMI value-reference arrays, attribute getters).
        """
        get, vrs = self._getter(vtype), tuple(vrs)
        return lambda: get(vrs)

    def writer(self, vtype: VarType, vrs: Sequence[int]):
        """A function ``(values) -> None`` setting the variables ``vrs``."""
        set_, vrs = self._setter(vtype), tuple(vrs)
        return lambda values: set_(vrs, values)

    def value_store(self, vtype: VarType, vrs: Sequence[int]):
        """``(mapping, keys)`` if the variables ``vrs`` live as plain ``mapping[key]``
        entries that may be read and written there directly between steps, with the
        same effect as :meth:`reader`/:meth:`writer`; ``None`` (the default) otherwise.

        Compiled step plans (:mod:`cosim.master.algorithms`) then copy connection
        values dict to dict instead of calling a reader and a writer.
        """
        return None

    # state (rollback), optional ------------------------------------------
    @property
    def can_get_and_set_state(self) -> bool:
        return self.description.can_get_and_set_state

    def get_state(self) -> Any:
        raise ComponentError("component cannot get/set its state", self.name)

    def set_state(self, state: Any) -> None:
        raise ComponentError("component cannot get/set its state", self.name)

    # conveniences by name (not for the hot loop) ------------------------
    def get(self, names: str | Sequence[str]) -> Any:
        """Values by variable name; a single name gives a single value."""
        single = isinstance(names, str)
        names = [names] if single else list(names)
        out = []
        for n in names:
            v = self.description.variable(n)
            out.append(self._getter(v.type)([v.vr])[0])
        return out[0] if single else out

    def set(self, values: Mapping[str, Any]) -> None:
        """Set values by variable name."""
        for n, val in values.items():
            v = self.description.variable(n)
            self._setter(v.type)([v.vr], [val])

    def _getter(self, t: VarType):
        return {VarType.REAL: self.get_real, VarType.INTEGER: self.get_integer,
                VarType.BOOLEAN: self.get_boolean, VarType.STRING: self.get_string}[t]

    def _setter(self, t: VarType):
        return {VarType.REAL: self.set_real, VarType.INTEGER: self.set_integer,
                VarType.BOOLEAN: self.set_boolean, VarType.STRING: self.set_string}[t]


def _coerce(var: Variable, value: Any) -> Any:
    if var.type == VarType.REAL:
        return float(value)
    if var.type == VarType.INTEGER:
        if isinstance(value, float) and not value.is_integer():
            raise ValueError(f"'{var.name}' is an Integer, got {value!r}")
        return int(value)
    if var.type == VarType.BOOLEAN:
        return bool(value)
    return str(value)


_RESERVED = {"name", "description", "time"}


class NativeComponent(Component):
    """Base for components written in Python.

    Subclasses set ``type_name`` and ``variables`` (a list made with :func:`Real`
    etc.; value references follow list order) and implement :meth:`initialize`
    and :meth:`step`. Each variable is a plain instance attribute of the same name,
    so physics code reads ``self.f_ref`` and writes ``self.f_out``; the batched
    getters and setters use precomputed attribute getters.

    ``initialize()`` runs on ``exit_initialization_mode`` and, in initialization
    mode, before outputs are read after inputs changed (so feed-through outputs
    are consistent, as with an FMU). ``get_state``/``set_state`` snapshot the
    instance dictionary, so any component whose state lives in attributes
    supports rollback.
    """

    type_name: str = ""
    type_description: str = ""
    variables: list[Variable] = []
    default_step: float | None = None

    _descriptions: dict[type, ModelDescription] = {}

    @classmethod
    def model_description(cls) -> ModelDescription:
        md = NativeComponent._descriptions.get(cls)
        if md is None:
            seen = set()
            variables = []
            for i, v in enumerate(cls.variables):
                if v.name in seen:
                    raise TypeError(f"{cls.__name__}: duplicate variable '{v.name}'")
                if v.name in _RESERVED or hasattr(NativeComponent, v.name):
                    raise TypeError(f"{cls.__name__}: variable name '{v.name}' is reserved")
                if not v.name.isidentifier():
                    raise TypeError(f"{cls.__name__}: variable name '{v.name}' "
                                    "must be a Python identifier")
                seen.add(v.name)
                variables.append(Variable(**{**v.__dict__, "vr": i}))
            md = ModelDescription(type_name=cls.type_name or cls.__name__,
                                  variables=variables,
                                  description=cls.type_description or (cls.__doc__ or "").strip().split("\n")[0],
                                  can_get_and_set_state=True,
                                  default_step=cls.default_step)
            NativeComponent._descriptions[cls] = md
        return md

    def __init__(self, name: str, parameters: Mapping[str, Any] | None = None):
        self.name = name
        self.description = self.model_description()
        self._names = [v.name for v in self.description.variables]
        self._getters: dict[tuple, Any] = {}
        self._setters: dict[tuple, tuple] = {}
        self._init_mode = False
        self._dirty = False
        self.time = 0.0
        for v in self.description.variables:
            setattr(self, v.name, v.start)
        for key, val in (parameters or {}).items():
            var = self.description.variable(key)
            if var.causality not in (Causality.PARAMETER, Causality.INPUT, Causality.LOCAL):
                raise KeyError(f"'{key}' of '{self.description.type_name}' is "
                               f"{var.causality.value}; only parameters, inputs and "
                               "locals take a start value")
            setattr(self, key, _coerce(var, val))
        self.check_parameters()

    # hooks for subclasses ---------------------------------------------------
    def check_parameters(self) -> None:
        """Raise ValueError if parameters are inconsistent (called after creation)."""

    def initialize(self) -> None:
        """Compute derived quantities, initial states and initial outputs."""

    def step(self, t: float, dt: float) -> None:
        """Advance from t to t + dt (s) with the current inputs."""
        raise NotImplementedError

    # Component interface ----------------------------------------------------
    def setup_experiment(self, start=0.0, stop=None, tolerance=None):
        self.time = start

    def enter_initialization_mode(self):
        self._init_mode = True
        self._dirty = True

    def exit_initialization_mode(self):
        self.initialize()
        self._init_mode = False
        self._dirty = False

    def do_step(self, t, dt):
        self.step(t, dt)
        self.time = t + dt

    def get_real(self, vrs):
        if self._dirty:
            self._dirty = False
            self.initialize()
        key = tuple(vrs)
        g = self._getters.get(key)
        if g is None:
            names = [self._names[i] for i in key]
            if len(names) == 1:
                one = operator.attrgetter(names[0])
                g = lambda obj: (one(obj),)  # noqa: E731
            else:
                g = operator.attrgetter(*names)
            self._getters[key] = g
        return list(g(self))

    get_integer = get_boolean = get_string = get_real

    def set_real(self, vrs, values):
        key = tuple(vrs)
        names = self._setters.get(key)
        if names is None:
            names = tuple(self._names[i] for i in key)
            self._setters[key] = names
        self.__dict__.update(zip(names, values))
        if self._init_mode:
            self._dirty = True

    set_integer = set_boolean = set_string = set_real

    def reader(self, vtype, vrs):
        names = [self._names[i] for i in vrs]
        if len(names) == 1:
            one = operator.attrgetter(names[0])
            return lambda: (one(self),)
        get = operator.attrgetter(*names)
        return lambda: get(self)

    def writer(self, vtype, vrs):
        names = tuple(self._names[i] for i in vrs)
        d = self.__dict__
        if len(names) == 1:
            name = names[0]
            return lambda values: d.__setitem__(name, values[0])
        return lambda values: d.update(zip(names, values))

    def value_store(self, vtype, vrs):
        cls = type(self)
        if cls.reader is not NativeComponent.reader or cls.writer is not NativeComponent.writer:
            return None   # a subclass with its own access: go through it
        names = tuple(self._names[i] for i in vrs)
        d = self.__dict__
        for name in names:   # a property or other descriptor would be bypassed
            if name not in d or inspect.isdatadescriptor(getattr(cls, name, None)):
                return None
        return d, names

    def get_state(self):
        state = {k: v for k, v in self.__dict__.items()
                 if k not in ("description", "_getters", "_setters", "_names")}
        return copy.deepcopy(state)

    def set_state(self, state):
        self.__dict__.update(copy.deepcopy(state))
