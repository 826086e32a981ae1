"""The full 1-DOF rig loop assembled in Python (for tests, benchmarks and examples).

Wiring (case 1 and case 2 alike)::

    wave.z      -> vessel.z_osc, observer.z_meas
    winch.l_w   -> vessel.l_w,    winch.v_w -> vessel.v_w
    vessel.T    -> winch.T,       vessel.<force_signal> -> ring.f
    ring.f_meas -> observer.f_meas
    ref.y       -> ctrl.f_ref,    observer.f_hat -> ctrl.f_fb
    ctrl.u      -> winch.u, observer.u

Gauss-Seidel order (:data:`ORDER`): wave, ref, winch, vessel, ring, observer, ctrl - the
winch and the observer use the command held from the previous step, the controller
samples at the end of the step.  The same wiring is in the scenarios (``scenarios/*.yaml``).
"""

from __future__ import annotations

from typing import Any, Mapping

from .. import registry

ORDER = ["wave", "ref", "winch", "vessel", "ring", "observer", "ctrl"]

CONNECTIONS = [
    ("wave.z", "vessel.z_osc"), ("wave.z", "observer.z_meas"),
    ("winch.l_w", "vessel.l_w"), ("winch.v_w", "vessel.v_w"),
    ("vessel.T", "winch.T"), ("vessel.T", "ring.f"),
    ("ring.f_meas", "observer.f_meas"),
    ("ref.y", "ctrl.f_ref"), ("observer.f_hat", "ctrl.f_fb"),
    ("ctrl.u", "winch.u"), ("ctrl.u", "observer.u"),
]


def rig_components(params: Mapping[str, Mapping[str, Any]] | None = None,
                   ref: tuple[str, Mapping[str, Any]] = ("constant", {"value": 5.0})):
    """Component instances {name: component} with per-name parameter overrides.

    The vessel's rig parameters (m, k1, y0, x0, g) are copied to the observer unless the
    observer's own overrides say otherwise; the winch's motor overrides likewise.
    """
    params = {k: dict(v) for k, v in (params or {}).items()}
    vessel_p = params.get("vessel", {})
    winch_p = params.get("winch", {})
    obs_p = {**{k: v for k, v in vessel_p.items() if k in ("m", "k1", "y0", "x0", "g")},
             **{k: v for k, v in winch_p.items() if k != "l_start"},
             **params.get("observer", {})}
    types = {"wave": "wave_sine", "winch": "motor_winch", "vessel": "heave_vessel",
             "ring": "force_ring", "observer": "force_observer", "ctrl": "force_controller"}
    comps = {n: registry.create(t, n, obs_p if n == "observer" else params.get(n, {}))
             for n, t in types.items()}
    comps["ref"] = registry.create(ref[0], "ref", {**ref[1], **params.get("ref", {})})
    return comps


def rig_system(params=None, ref=("constant", {"value": 5.0})):
    """A :class:`cosim.master.System` of the rig loop."""
    from ..master import System
    system = System()
    for name, comp in rig_components(params, ref).items():
        system.add(name, comp)
    for a, b in CONNECTIONS:
        system.connect(a, b)
    return system
