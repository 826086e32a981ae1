"""Import FMI 2.0 / 3.0 co-simulation FMUs as :class:`cosim.component.Component`.

Built on fmpy's low-level classes (``FMU2Slave``, ``FMU3Slave``) for loading the
shared library, but the hot loop (``do_step``, batched get/set) calls the C
functions directly with ctypes arrays precomputed per tuple of value
references, so one step of an FMU with one input and one output is three C
calls and no per-variable Python work.

Every FMI status worse than warning becomes a :class:`ComponentError` naming the
FMU file, the instance and the simulation time (s), with the FMU's last error
log message. A missing/corrupt file or a bad model description is a
:class:`UserError` located at the file.
"""

from __future__ import annotations

import ctypes
import logging
import os
import shutil
import tempfile
import weakref
import zipfile
from ctypes import byref, c_double, c_int, c_size_t, c_uint, c_void_p
from typing import Any, Callable, Mapping, Sequence

from ..component import (Causality, Component, ComponentError, ModelDescription, Variability,
                         Variable, VarType)
from ..errors import UserError

log = logging.getLogger("cosim.fmi")

_STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]
_LEVEL = [logging.DEBUG, logging.WARNING, logging.WARNING, logging.ERROR, logging.CRITICAL,
          logging.INFO]

# FMI type name -> (cosim VarType, FMI 3 function suffix)
_FMI3_TYPES = {
    "Float64": (VarType.REAL, "Float64"), "Float32": (VarType.REAL, "Float32"),
    "Int8": (VarType.INTEGER, "Int8"), "UInt8": (VarType.INTEGER, "UInt8"),
    "Int16": (VarType.INTEGER, "Int16"), "UInt16": (VarType.INTEGER, "UInt16"),
    "Int32": (VarType.INTEGER, "Int32"), "UInt32": (VarType.INTEGER, "UInt32"),
    "Int64": (VarType.INTEGER, "Int64"), "UInt64": (VarType.INTEGER, "UInt64"),
    "Enumeration": (VarType.INTEGER, "Int64"),
    "Boolean": (VarType.BOOLEAN, "Boolean"), "String": (VarType.STRING, "String"),
}
_FMI2_TYPES = {"Real": (VarType.REAL, "Real"), "Integer": (VarType.INTEGER, "Integer"),
               "Enumeration": (VarType.INTEGER, "Integer"),
               "Boolean": (VarType.BOOLEAN, "Boolean"), "String": (VarType.STRING, "String")}
_CAUSALITY = {"structuralParameter": Causality.PARAMETER,
              "none": Causality.LOCAL}           # FMI 1.0's "none" (fmpy keeps it)

# FMI integer type -> (min, max) of its C type; FMI 2 Integer is a C int
_INT_RANGE = {"Int8": (-2**7, 2**7 - 1), "UInt8": (0, 2**8 - 1),
              "Int16": (-2**15, 2**15 - 1), "UInt16": (0, 2**16 - 1),
              "Int32": (-2**31, 2**31 - 1), "UInt32": (0, 2**32 - 1),
              "Int64": (-2**63, 2**63 - 1), "UInt64": (0, 2**64 - 1),
              "Integer": (-2**31, 2**31 - 1)}


def _fmi3_ctype(suffix: str):
    from fmpy import fmi3
    return getattr(fmi3, "fmi3" + suffix)


def _fmi2_ctype(suffix: str):
    from fmpy import fmi2
    return getattr(fmi2, "fmi2" + suffix)


def _parse_start(vtype: VarType, text: str | None) -> Any:
    if text is None:
        return None
    if vtype == VarType.REAL:
        return float(text)
    if vtype == VarType.INTEGER:
        return int(text)
    if vtype == VarType.BOOLEAN:
        return text.strip() in ("true", "1")
    return text


def _coerce(vtype: VarType, value: Any) -> Any:
    """A parameter value as the Python type of ``vtype`` (ValueError/TypeError if it is not)."""
    if vtype == VarType.BOOLEAN:
        if isinstance(value, str):
            if value.strip().lower() not in ("true", "false", "1", "0"):
                raise ValueError(value)
            return value.strip().lower() in ("true", "1")
        if value not in (0, 1, True, False):
            raise ValueError(value)
        return bool(value)
    if vtype == VarType.INTEGER:
        if isinstance(value, float) and not value.is_integer():
            raise ValueError(value)
        return int(value)
    if vtype == VarType.REAL:
        if isinstance(value, bool):
            raise TypeError(value)
        return float(value)
    return str(value)


def read_description(path: str | os.PathLike, fmpy_md=None) -> tuple[ModelDescription, Any]:
    """The cosim :class:`ModelDescription` of an FMU file, and fmpy's own.

    Raises :class:`UserError` (at ``path``) for a missing or unreadable file, a
    bad zip, an invalid model description or an FMU without co-simulation.
    """
    import fmpy
    from fmpy.model_description import ValidationError

    path = os.fspath(path)
    if fmpy_md is None:
        if os.path.isdir(path):
            raise UserError("is a directory, expected an FMU file (.fmu)", path)
        if not os.path.isfile(path):
            from .build import unbuilt_hint
            hint = unbuilt_hint(path)
            raise UserError("FMU file not found" + (f": {hint}" if hint else ""), path)
        if not zipfile.is_zipfile(path):
            raise UserError("not an FMU: the file is not a zip archive", path)
        try:
            fmpy_md = fmpy.read_model_description(path, validate=True)
        except ValidationError as e:
            raise UserError("invalid modelDescription.xml: " + "; ".join(e.problems), path) from None
        except KeyError:
            raise UserError("not an FMU: the archive has no modelDescription.xml", path) from None
        except Exception as e:  # lxml syntax errors, bad attribute values, ...
            raise UserError(f"cannot read modelDescription.xml: {e}", path) from None
    md = fmpy_md
    if md.coSimulation is None:
        raise UserError(f"FMU '{md.modelName}' has no CoSimulation interface: it is "
                        f"{_interfaces(md)}; cosim imports co-simulation FMUs only", path)
    fmi3 = md.fmiVersion.startswith("3")
    types = _FMI3_TYPES if fmi3 else _FMI2_TYPES

    deps: dict[str, tuple[str, ...] | None] = {}
    inputs = {v.name for v in md.modelVariables if v.causality == "input"}
    for u in md.outputs:
        if u.dependencies is None:
            deps[u.variable.name] = None
        else:   # an FMI 3 alias of an input is the input itself (same value reference)
            deps[u.variable.name] = tuple(dict.fromkeys(
                _base(d).name for d in u.dependencies if _base(d).name in inputs))

    variables = []
    arrays = []
    for v in md.modelVariables:
        if v.type not in types:
            log.warning("%s: variable '%s' of type %s is not supported; skipped",
                        path, v.name, v.type)
            continue
        if getattr(v, "dimensions", None):
            if v.causality in ("input", "output", "parameter", "structuralParameter"):
                arrays.append(v.name)
            else:
                log.warning("%s: array variable '%s' is not supported; skipped", path, v.name)
            continue
        vtype = types[v.type][0]
        unit = v.unit or (v.declaredType.unit if v.declaredType is not None else None) or ""
        causality = _CAUSALITY.get(v.causality) or Causality(v.causality)
        try:
            start = _parse_start(vtype, v.start)
        except ValueError:
            raise UserError(f"variable '{v.name}': bad start value {v.start!r}", path) from None
        variables.append(Variable(
            name=v.name, causality=causality, variability=Variability(v.variability),
            type=vtype, unit=unit, start=start, description=v.description or "",
            min=float(v.min) if v.min not in (None, "") and vtype == VarType.REAL else None,
            max=float(v.max) if v.max not in (None, "") and vtype == VarType.REAL else None,
            vr=v.valueReference,
            depends_on=deps.get(_base(v).name, None) if causality == Causality.OUTPUT else ()))
    if arrays:
        raise UserError("array variables (FMI 3 dimensions) are not supported: "
                        + ", ".join(arrays), path)
    de = md.defaultExperiment
    step = float(de.stepSize) if de is not None and de.stepSize else None
    return ModelDescription(type_name=md.modelName, variables=variables,
                            description=md.description or "",
                            can_get_and_set_state=bool(md.coSimulation.canGetAndSetFMUstate),
                            default_step=step), fmpy_md


def _fmi_version(path) -> str:
    """The fmiVersion of the FMU at ``path`` ("" when it cannot be read: the caller's
    own checks then say why)."""
    import re
    try:
        with zipfile.ZipFile(os.fspath(path)) as z:
            head = z.read("modelDescription.xml")[:4096].decode("utf-8", "replace")
    except (OSError, KeyError, zipfile.BadZipFile):
        return ""
    m = re.search(r"""fmiVersion\s*=\s*["']([^"']*)""", head)
    return m.group(1) if m else ""


def _base(v):
    """The variable an FMI 3 alias stands for (fmpy lists aliases as copies), else ``v``."""
    return getattr(v, "alias", None) or v


def _interfaces(md) -> str:
    """What a non-co-simulation FMU is, for messages."""
    kinds = [k for k, attr in (("model exchange", "modelExchange"),
                               ("scheduled execution", "scheduledExecution"))
             if getattr(md, attr, None) is not None]
    return " and ".join(kinds) + " only" if kinds else "without any interface"


def integer_range(fmpy_var) -> tuple[int, int, str]:
    """(lo, hi, what) an FMI integer variable can hold: its C type's range narrowed by
    its declared min/max (``what`` names the bound, e.g. ``Int8`` or ``min/max``)."""
    vtype = fmpy_var.type if fmpy_var.type != "Enumeration" else "Int64"
    lo, hi = _INT_RANGE.get(vtype, _INT_RANGE["Int64"])
    what = f"{fmpy_var.type} range"
    dt = getattr(fmpy_var, "declaredType", None)
    for bound in ("min", "max"):
        text = getattr(fmpy_var, bound, None) or (getattr(dt, bound, None) if dt else None)
        if text not in (None, ""):
            try:
                x = int(text)
            except ValueError:
                continue
            if bound == "min" and x > lo:
                lo, what = x, "declared min/max"
            if bound == "max" and x < hi:
                hi, what = x, "declared min/max"
    return lo, hi, what


def runnable_problems(path: str | os.PathLike) -> list[str]:
    """Why the FMU at ``path`` cannot run here (empty if it can): no co-simulation
    interface, no binary for this platform, or it does not instantiate (e.g. a GUID /
    instantiation token its binary does not know). Instantiating runs the FMU's code."""
    import fmpy
    path = os.fspath(path)
    try:
        md = fmpy.read_model_description(path, validate=False)
    except Exception as e:  # noqa: BLE001 - fmpy's validation reports the details
        return [f"cannot read modelDescription.xml: {e}"]
    if md.coSimulation is None:
        return [f"no CoSimulation interface: it is {_interfaces(md)}; cosim imports "
                "co-simulation FMUs only"]
    fmi3 = md.fmiVersion.startswith("3")
    platform = fmpy.platform_tuple if fmi3 else fmpy.platform
    binary = f"binaries/{platform}/{md.coSimulation.modelIdentifier}{fmpy.sharedLibraryExtension}"
    with zipfile.ZipFile(path) as zf:
        if binary not in zf.namelist():
            have = sorted({n.split("/")[1] for n in zf.namelist()
                           if n.startswith("binaries/") and n.count("/") >= 2})
            return [f"no binary for this platform ({platform}): {binary} is missing "
                    f"(has: {', '.join(have) or 'none'})"]
    try:
        FmuComponent(path, "validate").free()
    except (UserError, ComponentError) as e:
        return [getattr(e, "message", str(e))]
    return []


class FmuState:
    """An FMU state snapshot (an opaque pointer owned by the FMU instance)."""

    __slots__ = ("ptr", "time", "_free", "__weakref__")

    def __init__(self, ptr: c_void_p, free: Callable[[c_void_p], None], time: float):
        self.ptr = ptr
        self.time = time  # s
        self._free = free

    def release(self) -> None:
        if self._free is not None and self.ptr:
            self._free(self.ptr)
        self._free = None
        self.ptr = None      # a released state can never be set again (use after free)

    def __del__(self):
        try:
            self.release()
        except Exception:
            pass


def set_start_values(comp, parameters: Mapping[str, Any], fmpy_vars: Mapping[str, Any]) -> None:
    """Set the start values ``parameters`` of FMU component ``comp`` (FMI 1, 2 or 3; it has
    ``description``, ``path`` and ``_setter``), each checked against its variable
    (``fmpy_vars``: name -> fmpy variable); a bad one is a UserError at
    ``FMU: parameters.KEY``."""
    for key, value in parameters.items():
        try:
            var = comp.description.variable(key)
        except KeyError as e:
            raise UserError(e.args[0], f"{comp.path}: parameters.{key}") from None
        if var.causality not in (Causality.PARAMETER, Causality.INPUT, Causality.LOCAL) \
                or var.variability == Variability.CONSTANT:
            raise UserError(f"'{key}' is {var.variability.value} {var.causality.value}; "
                            "only parameters, inputs and locals take a start value",
                            f"{comp.path}: parameters.{key}")
        where = f"{comp.path}: parameters.{key}"
        try:
            value = _coerce(var.type, value)
        except (TypeError, ValueError, OverflowError):
            raise UserError(f"expected a {var.type.value} for '{key}', got {value!r}",
                            where) from None
        if var.type == VarType.INTEGER:
            lo, hi, what = integer_range(fmpy_vars[key])
            if not lo <= value <= hi:
                raise UserError(f"{value} is out of range for '{key}': {what} is "
                                f"{lo} .. {hi}", where)
        try:
            comp._setter(var.type)([var.vr], [value])
        except ComponentError as e:
            raise UserError(f"the FMU rejected {key} = {value!r}: {e.message}", where) from None


class FmuComponent(Component):
    """A co-simulation FMU (FMI 2.0 or 3.0) as a cosim component.

    ``parameters`` (name -> value) are applied right after instantiation (start
    values of parameters, inputs or exact/approx locals). The archive is
    unpacked once into a temporary directory that :meth:`free` removes.
    """

    feedthrough_at_inputs = True    # FMI: outputs with direct feed-through valid after set

    def __new__(cls, path=None, *args, **kwargs):
        """An FMI 1.0 file gives a :class:`cosim.fmi.fmi1.Fmu1Component` instead."""
        if cls is FmuComponent and path is not None and _fmi_version(path).startswith("1"):
            from .fmi1 import Fmu1Component
            return Fmu1Component(path, *args, **kwargs)
        return super().__new__(cls)

    def __init__(self, path: str | os.PathLike, name: str,
                 parameters: Mapping[str, Any] | None = None, *,
                 logging_on: bool | None = None):
        from fmpy import extract
        from fmpy.fmi2 import FMU2Slave
        from fmpy.fmi3 import FMU3Slave

        self.path = os.fspath(path)
        self.name = name
        self.time = 0.0
        self.description, self.fmpy_md = read_description(self.path)
        md = self.fmpy_md
        self.fmi3 = md.fmiVersion.startswith("3")
        # pythonfmu's FMUs (cosim's exporter too) compute their outputs only in doStep
        if (md.generationTool or "").startswith("PythonFMU"):
            self.feedthrough_at_inputs = False
        self._types = _FMI3_TYPES if self.fmi3 else _FMI2_TYPES
        self._fmi_type_of = {v.valueReference: v.type for v in md.modelVariables}
        self._fmpy_var = {v.name: v for v in md.modelVariables}
        self._last_error = ""
        self._freed = False
        self._failed = False
        self._fatal = False
        self._live = [True]          # cleared by free(); checked by prepared readers/writers
        self._states: "weakref.WeakSet[FmuState]" = weakref.WeakSet()
        self._start, self._stop, self._tol = 0.0, None, None
        self._set_up = False
        self._instantiated = False
        self._get_cache: dict[tuple, Callable] = {}
        self._set_cache: dict[tuple, Callable] = {}

        tmp = tempfile.mkdtemp(prefix=f"cosim_fmu_{name}_")
        self._cleanup = weakref.finalize(self, shutil.rmtree, tmp, True)
        try:
            self.unzip_dir = extract(self.path, tmp)
        except Exception as e:
            self._cleanup()
            raise UserError(f"cannot unpack FMU: {e}", self.path) from None
        if logging_on is None:
            logging_on = log.isEnabledFor(logging.DEBUG)
        ident = md.coSimulation.modelIdentifier
        try:
            cls = FMU3Slave if self.fmi3 else FMU2Slave
            self._fmu = cls(guid=md.guid, unzipDirectory=str(self.unzip_dir),
                            modelIdentifier=ident, instanceName=name)
        except Exception as e:
            self._cleanup()
            raise UserError(f"cannot load the FMU's binary for this platform: {e}", self.path) from None
        f = self._fmu._functions
        self._f = f
        try:
            if self.fmi3:
                self._instantiate3(logging_on)
            else:
                self._instantiate2(logging_on)
        except Exception:
            self._fmu.freeLibrary()
            self._cleanup()
            raise
        self._instantiated = True
        self._c = self._fmu.component
        self._cv = c_void_p(self._c)
        # do_step: raw C call with preallocated arguments (time values are assigned)
        self._step_name = "fmi3DoStep" if self.fmi3 else "fmi2DoStep"
        self._do_step_c = self._raw(self._step_name)
        self._t_c, self._dt_c = c_double(), c_double()
        # noSetFMUStatePriorToCurrentPoint: promised (as libcosim does) until a snapshot
        # is taken; from the first get_state on a rollback may follow, so it is withdrawn.
        # (Some FMUs that can roll back stop advancing when it is never promised.)
        self._no_prior_c = ctypes.c_bool(True) if self.fmi3 else c_int(1)
        if self.fmi3:
            self._terminate_c = ctypes.c_bool()
            self._last_c = c_double()
            self._step_args = (self._cv, self._t_c, self._dt_c, self._no_prior_c,
                               byref(ctypes.c_bool()), byref(self._terminate_c),
                               byref(ctypes.c_bool()), byref(self._last_c))
        else:
            self._step_args = (self._cv, self._t_c, self._dt_c, self._no_prior_c)
        self._do_step = self.do_step = self._make_do_step()
        self._start_values = dict(parameters or {})
        if parameters:
            try:
                self._apply_parameters(parameters)
            except BaseException:
                self.free()
                raise

    # instantiation -----------------------------------------------------------
    def _log_message(self, status: int, category: bytes | None, message: bytes | None) -> None:
        text = (message or b"").decode("utf-8", "replace")
        cat = (category or b"").decode("utf-8", "replace")
        level = _LEVEL[status] if 0 <= status < len(_LEVEL) else logging.ERROR
        if status >= 2:
            self._last_error = text
        log.log(level, "%s [%s] %s%s", self.name, _STATUS[status] if status < 6 else status,
                f"{cat}: " if cat else "", text)

    def _instantiate2(self, logging_on: bool) -> None:
        from fmpy import calloc, free
        from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
        from fmpy.logging import addLoggerProxy

        def logger(env, instance, status, category, message):
            self._log_message(status, category, message)

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(cb))  # formats the variadic message in C
        self._callbacks = cb
        try:
            self._fmu.instantiate(callbacks=cb, loggingOn=logging_on)
        except Exception:
            raise self._instantiate_failed("fmi2Instantiate") from None

    def _instantiate3(self, logging_on: bool) -> None:
        def logger(env, status, category, message):
            self._log_message(status, category, message)
        try:
            self._fmu.instantiate(loggingOn=logging_on, logMessage=logger)
        except Exception:
            raise self._instantiate_failed("fmi3InstantiateCoSimulation") from None

    def _instantiate_failed(self, fname: str) -> UserError:
        """The FMU gave no instance: bad input (its file), not a failure at run time."""
        token = "instantiation token" if self.fmi3 else "GUID"
        msg = (f"{fname} returned no instance (the FMU refused to start: e.g. its {token} "
               f"does not match its binary, resources are missing or it needs a licence)")
        if self._last_error:
            msg += f"; the FMU logged: {self._last_error}"
        return UserError(msg, self.path)

    def _apply_parameters(self, parameters: Mapping[str, Any]) -> None:
        """Set start values; FMI 3 structural parameters first, in configuration mode."""
        structural = {v.name for v in self.fmpy_md.modelVariables
                      if v.causality == "structuralParameter"}
        first = {k: v for k, v in parameters.items() if k in structural}
        if first:
            self._call("fmi3EnterConfigurationMode")
            self._set_parameters(first)
            self._call("fmi3ExitConfigurationMode")
        self._set_parameters({k: v for k, v in parameters.items() if k not in structural})

    def _set_parameters(self, parameters: Mapping[str, Any]) -> None:
        set_start_values(self, parameters, self._fmpy_var)

    # errors ------------------------------------------------------------------
    def _error(self, what: str) -> ComponentError:
        msg = f"FMU '{os.path.basename(self.path)}': {what}"
        if self._last_error:
            msg += f": {self._last_error}"
        self._last_error = ""
        return ComponentError(msg, self.name, self.time)

    def _check(self, status: int, fname: str) -> None:
        if status > 1:
            if status >= 3:
                self._failed = True      # FMI: no terminate after Error/Fatal
                if status == 4:
                    self._fatal = True   # ... and nothing at all after Fatal
            label = _STATUS[status] if 0 <= status < 6 else f"illegal status {status}"
            raise self._error(f"{fname} returned {'fmi3' if self.fmi3 else 'fmi2'}{label}")

    def _after_free(self, what: str) -> ComponentError:
        return ComponentError(f"FMU '{os.path.basename(self.path)}': {what} after free",
                              self.name, self.time)

    def _call(self, fname: str, *args) -> int:
        """Call an FMI function by name (lifecycle calls), checking the status."""
        if self._freed:
            raise self._after_free(fname)
        status = self._f[fname](self._c, *args)
        self._check(status, fname)
        return status

    # lifecycle -----------------------------------------------------------------
    def setup_experiment(self, start=0.0, stop=None, tolerance=None):
        self._start, self._stop, self._tol = start, stop, tolerance
        self.time = start
        self._set_up = True
        if not self.fmi3:
            self._call("fmi2SetupExperiment", tolerance is not None, tolerance or 0.0,
                       start, stop is not None, stop or 0.0)

    def enter_initialization_mode(self):
        if not self.fmi3 and not self._set_up:   # FMI 2 requires fmi2SetupExperiment first
            self.setup_experiment(self._start, self._stop, self._tol)
        if self.fmi3:
            self._call("fmi3EnterInitializationMode", self._tol is not None, self._tol or 0.0,
                       self._start, self._stop is not None, self._stop or 0.0)
        else:
            self._call("fmi2EnterInitializationMode")
            # set again: some FMI 2 FMUs (20-sim's) reset their parameters in
            # fmi2SetupExperiment/EnterInitializationMode; FMI 2 allows setting the
            # same variables here, and libcosim sets them only here
            self._set_parameters(self._start_values)

    def exit_initialization_mode(self):
        self._call("fmi3ExitInitializationMode" if self.fmi3 else "fmi2ExitInitializationMode")

    def do_step(self, t, dt):
        """Advance from t to t + dt (s); replaced per instance by :meth:`_make_do_step`."""
        self._do_step(t, dt)

    def _make_do_step(self) -> Callable[[float, float], None]:
        """The hot-loop ``do_step``: preallocated ctypes arguments, no attribute lookups."""
        fn, args, name = self._do_step_c, self._step_args, self._step_name
        t_c, dt_c, live, check = self._t_c, self._dt_c, self._live, self._check
        terminate = self._terminate_c if self.fmi3 else None
        comp = self

        def do_step(t, dt):
            if not live[0]:
                raise comp._after_free("do_step")
            t_c.value = t
            dt_c.value = dt
            status = fn(*args)
            if status > 1 or (terminate is not None and terminate.value):
                return comp._step_problem(status, t, dt)
            comp.time = t + dt
        return do_step

    def _step_problem(self, status: int, t: float, dt: float) -> None:
        """A step that failed, or one after which the FMU asks to end the simulation
        (FMI 3 ``terminateSimulation``; FMI 2 ``fmi2Discard`` with ``fmi2Terminated``).

        The latter is a normal end of this component's run: its end time (s, the last
        successful time) goes to :attr:`end_requests` if the execution gave one;
        otherwise it is a :class:`ComponentError` as before.
        """
        self.time = t
        end = None
        if self.fmi3 and self._terminate_c.value and status <= 2:
            end = t + dt if status <= 1 else self._last_c.value
        elif not self.fmi3 and status == 2 and self._fmi2_terminated():
            end = self._fmi2_last_successful_time(t)
        if end is None:
            self._check(status, self._step_name)
            return
        self.time = min(max(end, t), t + dt)
        if self.end_requests is None:
            raise self._error("the FMU requested to terminate the simulation")
        log.info("%s: the FMU ends the simulation at t = %.9g s", self.name, self.time)
        self.end_requests.append((self.name, self.time))

    end_requests: list | None = None  # set by the execution: (name, t_end s) ends the run

    def _fmi2_terminated(self) -> bool:
        from fmpy.fmi2 import fmi2Boolean, fmi2Terminated
        value = fmi2Boolean()
        st = self._f["fmi2GetBooleanStatus"](self._c, fmi2Terminated, byref(value))
        return st <= 1 and bool(value.value)

    def _fmi2_last_successful_time(self, t: float) -> float:
        from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Real
        value = fmi2Real()
        st = self._f["fmi2GetRealStatus"](self._c, fmi2LastSuccessfulTime, byref(value))
        return value.value if st <= 1 else t

    def terminate(self):
        if not self._freed and not self._failed:
            self._call("fmi3Terminate" if self.fmi3 else "fmi2Terminate")

    def free(self):
        """Free the instance, unload the library and remove the unpacked files (after an
        fmi2Fatal/fmi3Fatal nothing is called: FMI allows no call then)."""
        if self._freed:
            return
        self._live[0] = False
        self._freed = True
        try:
            for s in list(self._states):
                if self._fatal:   # FMI: after Fatal no function may be called any more
                    s._free = s.ptr = None
                else:
                    s.release()
            if self._instantiated and not self._fatal:
                self._fmu.freeInstance()
        finally:
            self._cleanup()

    # batched values -------------------------------------------------------------
    def _groups(self, vrs: tuple, vtype: VarType) -> list[tuple[str, list[int]]]:
        """Split ``vrs`` into runs by FMI function suffix (one run in the usual case).

        FMI 2 value references are only unique per type, so there the function
        follows from ``vtype``; FMI 3 ones are unique, and Float32/Int8/... differ.
        """
        if not self.fmi3:
            return [(vtype.value, list(range(len(vrs))))]
        groups: dict[str, list[int]] = {}
        for i, vr in enumerate(vrs):
            ftype = self._fmi_type_of.get(vr)
            if ftype is None or self._types[ftype][0] != vtype:
                raise ComponentError(f"FMU '{os.path.basename(self.path)}' has no {vtype.value} "
                                     f"variable with value reference {vr}", self.name, self.time)
            groups.setdefault(self._types[ftype][1], []).append(i)
        return list(groups.items())

    def _ctype(self, suffix: str):
        return _fmi3_ctype(suffix) if self.fmi3 else _fmi2_ctype(suffix)

    def _raw(self, fname: str):
        """The C function without ctypes argument conversion (args are passed pre-converted)."""
        fn = self._fmu.dll._FuncPtr((fname, self._fmu.dll))
        fn.restype = c_int
        return fn

    def _parts(self, vrs: tuple, vtype: VarType, prefix: str) -> list[tuple]:
        """Per FMI type: (raw C function, its argument tuple, value array, positions, name)."""
        if self._freed:
            raise self._after_free(prefix)
        parts = []
        for suffix, idx in self._groups(vrs, vtype):
            n = len(idx)
            vra = (c_uint * n)(*[vrs[i] for i in idx])
            vals = (self._ctype(suffix) * n)()
            fname = prefix + suffix
            size = c_size_t(n)
            args = (self._cv, vra, size, vals, size) if self.fmi3 else (self._cv, vra, size, vals)
            parts.append((self._raw(fname), args, vals, idx, fname))
        return parts

    def _make_getter(self, vrs: tuple, vtype: VarType) -> Callable[[], list]:
        parts = self._parts(vrs, vtype, "fmi3Get" if self.fmi3 else "fmi2Get")
        check, live, after_free = self._check, self._live, self._after_free
        conv = {VarType.STRING: lambda xs: [x.decode("utf-8") if x else "" for x in xs],
                VarType.BOOLEAN: lambda xs: [bool(x) for x in xs]}.get(vtype)
        if len(parts) == 1 and conv is None and len(vrs) == 1:
            fn, args, vals, _, fname = parts[0]

            def get_one():
                if not live[0]:
                    raise after_free(fname)
                status = fn(*args)
                if status > 1:
                    check(status, fname)
                return [vals[0]]
            return get_one
        if len(parts) == 1 and conv is None:
            fn, args, vals, _, fname = parts[0]

            def get():
                if not live[0]:
                    raise after_free(fname)
                status = fn(*args)
                if status > 1:
                    check(status, fname)
                return vals[:]
            return get

        def get_many():
            if not live[0]:
                raise after_free("get")
            out = [None] * len(vrs)
            for fn, args, vals, idx, fname in parts:
                status = fn(*args)
                if status > 1:
                    check(status, fname)
                got = conv(vals[:]) if conv else vals[:]
                for i, v in zip(idx, got):
                    out[i] = v
            return out
        return get_many

    def _make_setter(self, vrs: tuple, vtype: VarType) -> Callable[[Sequence], None]:
        setter = self._make_raw_setter(vrs, vtype)
        if vtype != VarType.INTEGER:
            return setter
        # ctypes would wrap an out-of-range integer silently (Int8 300 -> 44): refuse it
        by_vr = {v.valueReference: v for v in self.fmpy_md.modelVariables
                 if self._types.get(v.type, (None,))[0] == VarType.INTEGER}
        bounds = [(by_vr[vr].name, *integer_range(by_vr[vr])) if vr in by_vr else None
                  for vr in vrs]

        def set_checked(values):
            for b, x in zip(bounds, values):
                if b is not None and not b[1] <= x <= b[2]:
                    raise ComponentError(f"FMU '{os.path.basename(self.path)}': {x} is out of "
                                         f"range for '{b[0]}': {b[3]} is {b[1]} .. {b[2]}",
                                         self.name, self.time)
            setter(values)
        return set_checked

    def _make_raw_setter(self, vrs: tuple, vtype: VarType) -> Callable[[Sequence], None]:
        parts = self._parts(vrs, vtype, "fmi3Set" if self.fmi3 else "fmi2Set")
        check, live, after_free = self._check, self._live, self._after_free
        if len(parts) == 1 and vtype in (VarType.REAL, VarType.INTEGER) and len(vrs) == 1:
            fn, args, vals, _, fname = parts[0]

            def set_one(values):
                if not live[0]:
                    raise after_free(fname)
                vals[0] = values[0]
                status = fn(*args)
                if status > 1:
                    check(status, fname)
            return set_one
        if len(parts) == 1 and vtype in (VarType.REAL, VarType.INTEGER):
            fn, args, vals, _, fname = parts[0]

            def set_(values):
                if not live[0]:
                    raise after_free(fname)
                vals[:] = values
                status = fn(*args)
                if status > 1:
                    check(status, fname)
            return set_

        keep = []  # keep encoded strings alive during the call

        def set_many(values):
            if not live[0]:
                raise after_free("set")
            for fn, args, vals, idx, fname in parts:
                if vtype == VarType.STRING:
                    keep[:] = [str(values[i]).encode("utf-8") for i in idx]
                    vals[:] = keep
                elif vtype == VarType.BOOLEAN:
                    vals[:] = [bool(values[i]) for i in idx]
                else:
                    vals[:] = [values[i] for i in idx]
                status = fn(*args)
                if status > 1:
                    check(status, fname)
        return set_many

    def _get(self, vrs, vtype):
        key = (vtype, tuple(vrs))
        g = self._get_cache.get(key)
        if g is None:
            g = self._get_cache[key] = self._make_getter(key[1], vtype)
        return g()

    def _set(self, vrs, values, vtype):
        key = (vtype, tuple(vrs))
        s = self._set_cache.get(key)
        if s is None:
            s = self._set_cache[key] = self._make_setter(key[1], vtype)
        s(values)

    def get_real(self, vrs):
        return self._get(vrs, VarType.REAL)

    def set_real(self, vrs, values):
        self._set(vrs, values, VarType.REAL)

    def get_integer(self, vrs):
        return self._get(vrs, VarType.INTEGER)

    def set_integer(self, vrs, values):
        self._set(vrs, values, VarType.INTEGER)

    def get_boolean(self, vrs):
        return self._get(vrs, VarType.BOOLEAN)

    def set_boolean(self, vrs, values):
        self._set(vrs, values, VarType.BOOLEAN)

    def get_string(self, vrs):
        return self._get(vrs, VarType.STRING)

    def set_string(self, vrs, values):
        self._set(vrs, values, VarType.STRING)

    def reader(self, vtype: VarType, vrs: Sequence[int]) -> Callable[[], list]:
        """A prepared ``() -> values`` for ``vrs`` (one C call per FMI type)."""
        return self._make_getter(tuple(vrs), vtype)

    def writer(self, vtype: VarType, vrs: Sequence[int]) -> Callable[[Sequence], None]:
        """A prepared ``(values) -> None`` for ``vrs`` (one C call per FMI type)."""
        return self._make_setter(tuple(vrs), vtype)

    # state ------------------------------------------------------------------------
    def _require_state(self):
        if not self.description.can_get_and_set_state:
            raise ComponentError(f"FMU '{os.path.basename(self.path)}' cannot get/set its "
                                 "state (canGetAndSetFMUstate is false)", self.name, self.time)

    def get_state(self) -> FmuState:
        """Snapshot the FMU state; the snapshot is freed when dropped or on :meth:`free`."""
        self._require_state()
        self._no_prior_c.value = False      # a rollback to this snapshot may follow
        ptr = c_void_p()
        self._call("fmi3GetFMUState" if self.fmi3 else "fmi2GetFMUstate", byref(ptr))
        fname = "fmi3FreeFMUState" if self.fmi3 else "fmi2FreeFMUstate"
        fn = self._f[fname]
        c = self._c
        state = FmuState(ptr, lambda p: fn(c, byref(p)), self.time)
        self._states.add(state)
        return state

    def set_state(self, state: FmuState) -> None:
        self._require_state()
        if not isinstance(state, FmuState) or not state.ptr or state not in self._states:
            # another instance's (or a released) snapshot would be memory the FMU does not own
            raise ComponentError("set_state: not a state of this FMU instance (or released)",
                                 self.name, self.time)
        self._call("fmi3SetFMUState" if self.fmi3 else "fmi2SetFMUstate", state.ptr)
        self.time = state.time

    def __repr__(self):
        return (f"FmuComponent({self.path!r}, {self.name!r}, FMI "
                f"{self.fmpy_md.fmiVersion})")
