"""Drive a mooring component alone: a heave history in, its outputs out."""

from pathlib import Path

from cosim import registry

ROOT = Path(__file__).resolve().parents[2]
LINE = ROOT / "scenarios" / "mooring" / "fpso_line.txt"


def make(type_name, **params):
    c = registry.create(type_name, "mooring", {"file": str(LINE), **params})
    c.setup_experiment(0.0)
    c.enter_initialization_mode()
    c.exit_initialization_mode()
    return c


def run(c, heave, dt, n, outputs=("f_ref", "T1")):
    """Step ``c`` n times by dt with heave(t + dt) (Gauss-Seidel order); rows of outputs."""
    rows = []
    for k in range(n):
        t = k * dt
        c.heave = heave(t + dt)
        c.do_step(t, dt)
        rows.append(tuple(getattr(c, o) for o in outputs))
    return rows
