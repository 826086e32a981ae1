"""cosim: co-simulation for real-time hybrid model testing of moored floating structures.

Roles (after libcosim): a *model* (component type) is a factory registered by name;
a *component* (slave) has the FMI-like interface of :mod:`cosim.component`; the
*algorithm* in :mod:`cosim.master` steps components; *observers* record and
*events* (manipulators) inject scenario changes.
"""

__version__ = "0.1.0"
