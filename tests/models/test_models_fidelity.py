"""Fidelity: the co-simulated rig (components + master, Gauss-Seidel) against the
independent monolithic solve_ivp model of cosim/models/monolithic.py.

Open loop (the controller is a sampled device by design): the winch gets a sine command,
the oscillator heaves, the stiff elastic line couples winch and vessel.  The error must
be small at 1 ms and shrink with the step (first order: the command is held over a step).
"""

import math

import numpy as np
import pytest

from cosim import registry
from cosim.master import Execution, System
from cosim.models.monolithic import RigParameters, simulate
from cosim.observers import MemoryRecorder

STOP = 1.0
U = (2.0, 0.8)            # command amplitude V, period s
WAVE = (0.057, 1.55)      # heave amplitude m, period s


def u_of_t(t):
    return U[0] * math.sin(2 * math.pi * t / U[1])


def z_of_t(t):
    return 0.5 + WAVE[0] * math.sin(2 * math.pi * t / WAVE[1])


def cosim(h, m, x0, l0):
    s = System()
    s.add("wave", registry.create("wave_sine", "wave", {"amplitude": WAVE[0], "period": WAVE[1]}))
    s.add("u", registry.create("sine", "u", {"amplitude": U[0], "period": U[1]}))
    s.add("winch", registry.create("motor_winch", "winch", {"l_start": l0}))
    s.add("vessel", registry.create("heave_vessel", "vessel", {"m": m, "x0": x0}))
    for a, b in [("wave.z", "vessel.z_osc"), ("winch.l_w", "vessel.l_w"),
                 ("winch.v_w", "vessel.v_w"), ("vessel.T", "winch.T"), ("u.y", "winch.u")]:
        s.connect(a, b)
    ex = Execution(s, algorithm="gauss-seidel", base_step=h, stop=STOP)
    rec = MemoryRecorder(["vessel.T", "winch.l_w"])
    ex.add_observer(rec)
    assert ex.run().status == "completed"
    return rec.frame()


@pytest.mark.parametrize("m,x0,tol_1ms", [(0.0, 0.8, 0.02), (0.64, 1.0, 0.1)])
def test_cosim_matches_monolithic_and_converges(m, x0, tol_1ms):
    l0 = (5.0 + m * 9.81) / 50.0 + 0.8 - x0           # about 5 N at the start
    t = np.arange(0.0, STOP + 1e-9, 0.004)
    oracle = simulate(RigParameters(m=m, x0=x0), u_of_t, z_of_t, t, l0, rtol=1e-7, atol=1e-9)
    assert np.ptp(oracle["T"]) > 3.0                 # a real excursion, several newtons
    errors = {}
    for h in (0.002, 0.001):
        df = cosim(h, m, x0, l0)
        k = int(round(0.004 / h))
        T = df["vessel.T"].to_numpy()[::k]
        assert np.min(df["vessel.T"]) >= 0.0
        errors[h] = float(np.max(np.abs(T - oracle["T"])))
        err_l = float(np.max(np.abs(df["winch.l_w"].to_numpy()[::k] - oracle["l_w"])))
        assert err_l < 0.5e-3 * h / 0.001             # m: the drum position, 0.1 mm at 1 ms
    assert errors[0.001] < tol_1ms                    # N
    assert errors[0.002] / errors[0.001] > 1.6        # shrinking with the step (order ~1)


if __name__ == "__main__":   # the convergence table: python tests/models/test_models_fidelity.py
    import json
    table = []
    for m, x0 in ((0.0, 0.8), (0.64, 1.0)):
        l0 = (5.0 + m * 9.81) / 50.0 + 0.8 - x0
        t = np.arange(0.0, STOP + 1e-9, 0.004)
        p = RigParameters(m=m, x0=x0)
        oracle = simulate(p, u_of_t, z_of_t, t, l0)
        rigid = simulate(p, u_of_t, z_of_t, t, l0, line="rigid")
        row = {"m_kg": m, "T_range_N": [round(float(oracle["T"].min()), 3),
                                        round(float(oracle["T"].max()), 3)],
               "rigid_vs_elastic_oracle_max_dT_N": round(float(np.max(np.abs(
                   rigid["T"] - oracle["T"]))), 4)}
        for h in (0.004, 0.002, 0.001, 0.0005):
            T = cosim(h, m, x0, l0)["vessel.T"].to_numpy()[::int(round(0.004 / h))]
            row[f"max_dT_N_h={h}"] = float(f"{np.max(np.abs(T - oracle['T'])):.3g}")
        table.append(row)
    print(json.dumps(table, indent=1))
