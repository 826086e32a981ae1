"""FMI 1.0 co-simulation FMUs as components (thin, over fmpy's ``FMU1Slave``).

FMI 1.0 has no initialization mode: start values are set after instantiation,
``exit_initialization_mode`` calls ``fmiInitializeSlave`` (libcosim's
``start_simulation`` does the same), and values read before it (while the master
propagates start values) are whatever the FMU gives then, as in libcosim. FMI 1.0
declares no output dependencies, so every output counts as depending on every
input. No state get/set (FMI 1.0 has none). :class:`cosim.fmi.FmuComponent`
returns one of these for an FMI 1.0 file.
"""

from __future__ import annotations

import os
import shutil
from typing import Any, Mapping

from ..component import Component, ComponentError
from ..errors import UserError


class Fmu1Component(Component):
    """An FMI 1.0 co-simulation FMU; ``parameters`` as for :class:`FmuComponent`."""

    def __init__(self, path: str | os.PathLike, name: str,
                 parameters: Mapping[str, Any] | None = None, **_options):
        from fmpy import extract
        from fmpy.fmi1 import FMU1Slave
        from .importer import read_description, set_start_values
        self.path = os.fspath(path)
        self.name = name
        self.time = 0.0
        self.description, self.fmpy_md = read_description(self.path)
        md = self.fmpy_md
        self._unzipped = extract(self.path)
        self._fmu = FMU1Slave(guid=md.guid, unzipDirectory=self._unzipped,
                              modelIdentifier=md.coSimulation.modelIdentifier,
                              instanceName=name)
        self._start, self._stop = 0.0, None
        self._initialized = self._freed = False
        try:
            self._fmu.instantiate()
            if not self._fmu.component:
                raise UserError("fmiInstantiateSlave returned no instance (e.g. its GUID "
                                "does not match its binary)", self.path)
            set_start_values(self, parameters or {}, {v.name: v for v in md.modelVariables})
        except BaseException:
            self.free()
            raise

    def _call(self, what: str, fn, *args):
        if self._freed:
            raise ComponentError(f"FMU '{os.path.basename(self.path)}': {what} after free",
                                 self.name, self.time)
        try:
            return fn(*args)
        except Exception as e:  # noqa: BLE001 - fmpy's FMICallException and ctypes errors
            raise ComponentError(f"FMU '{os.path.basename(self.path)}': {e}", self.name,
                                 self.time) from None

    # lifecycle ---------------------------------------------------------------
    def setup_experiment(self, start=0.0, stop=None, tolerance=None):
        self._start, self._stop = start, stop
        self.time = start

    def enter_initialization_mode(self):
        pass

    def exit_initialization_mode(self):
        self._call("fmiInitializeSlave", self._fmu.initialize, self._start, self._stop)
        self._initialized = True

    def do_step(self, t, dt):
        self._call("fmiDoStep", self._fmu.doStep, t, dt)
        self.time = t + dt

    def terminate(self):
        if self._initialized and not self._freed:
            self._initialized = False
            self._call("fmiTerminateSlave", self._fmu.terminate)

    def free(self):
        if self._freed:
            return
        self._freed = True
        try:
            if getattr(self._fmu, "component", None):
                self._fmu.freeInstance()
        finally:
            shutil.rmtree(self._unzipped, ignore_errors=True)

    # values ------------------------------------------------------------------
    def get_real(self, vrs):
        return [float(v) for v in self._call("fmiGetReal", self._fmu.getReal, list(vrs))]

    def set_real(self, vrs, values):
        self._call("fmiSetReal", self._fmu.setReal, list(vrs), [float(v) for v in values])

    def get_integer(self, vrs):
        return self._call("fmiGetInteger", self._fmu.getInteger, list(vrs))

    def set_integer(self, vrs, values):
        self._call("fmiSetInteger", self._fmu.setInteger, list(vrs), [int(v) for v in values])

    def get_boolean(self, vrs):
        return [bool(v) for v in self._call("fmiGetBoolean", self._fmu.getBoolean, list(vrs))]

    def set_boolean(self, vrs, values):
        self._call("fmiSetBoolean", self._fmu.setBoolean, list(vrs), [bool(v) for v in values])

    def get_string(self, vrs):
        return [(v or b"").decode("utf-8", "replace")
                for v in self._call("fmiGetString", self._fmu.getString, list(vrs))]

    def set_string(self, vrs, values):
        self._call("fmiSetString", self._fmu.setString, list(vrs), [str(v) for v in values])

    def __repr__(self):
        return f"Fmu1Component({self.path!r}, {self.name!r}, FMI 1.0)"

