"""The thesis rig's physics as native components (MODELS.md sections 4-6).

Types: ``wave_sine`` (oscillator), ``heave_vessel`` (spring, mass and the elastic
tension-only line), ``motor_winch`` (drive, motor, gearhead, pulley), ``force_ring``
(sensor), ``force_observer`` (Luenberger observer), ``force_controller`` (PID),
``lookup_mooring`` (hysteretic force table), ``moordyn_mooring`` (MoorDyn dynamic lines)
and ``catenary_mooring`` (MoorPy quasi-static lines), both at full scale behind a Froude
interface (:mod:`cosim.models.scaled_mooring`).  :mod:`cosim.models.monolithic` is an
independent single-ODE model of the same rig used as the fidelity oracle.

Sign convention of the rig: positions positive *down* from the roof; tensions positive;
positive winch command winds line in and raises the tension.
"""

from . import allocation, barge, controller, mooring, observer, sensor, vessel, wave, winch  # noqa: F401
from . import winch_line  # noqa: F401
from . import catenary_mooring, moordyn_mooring  # noqa: F401
