"""Helpers for the rig-model tests: build and step components by hand."""

from cosim import registry


class Loop:
    """Components stepped by hand in a fixed order with explicit wiring (no master)."""

    def __init__(self, comps, wires, order):
        self.c, self.wires, self.order = comps, wires, order
        for comp in comps.values():
            comp.setup_experiment(0.0)
            comp.enter_initialization_mode()
        for _ in range(3):          # propagate feed-through at initialization
            self._propagate(None)
        for comp in comps.values():
            comp.exit_initialization_mode()
        self.t = 0.0

    def _propagate(self, dst_name):
        for (src, dst) in self.wires:
            sn, sv = src.split(".")
            dn, dv = dst.split(".")
            if dst_name is None or dn == dst_name:
                self.c[dn].set({dv: self.c[sn].get(sv)})

    def step(self, dt):
        for name in self.order:
            self._propagate(name)
            self.c[name].do_step(self.t, dt)
        self.t += dt


def started(type_name, name=None, inputs=None, **params):
    """A component created, initialized with ``inputs`` set, ready to step at t = 0."""
    comp = registry.create(type_name, name or type_name, params)
    comp.setup_experiment(0.0)
    comp.enter_initialization_mode()
    if inputs:
        comp.set(inputs)
    comp.exit_initialization_mode()
    return comp
