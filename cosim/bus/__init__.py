"""The cosim bus: components in their own processes and hosts over Eclipse Zenoh.

* :mod:`~cosim.bus.keys` - versioned key layout ``cosim/v1/<run>/<component>/...``
* :mod:`~cosim.bus.codec` - binary messages (header + float64 array, never pickle)
* :mod:`~cosim.bus.session` - sessions: loopback peer by default, router, config files, auth
* :mod:`~cosim.bus.server` - ``cosim serve``: one component on the bus
* :mod:`~cosim.bus.remote` - :class:`RemoteComponent`, the master's view of a served one
* :mod:`~cosim.bus.deploy` - spawned servers, shared sessions, :func:`remote_from_scenario`
* :mod:`~cosim.bus.telemetry` - :class:`TelemetryPublisher` observer and ``cosim monitor``
"""

from .deploy import connect_remote, remote_from_scenario, spawn_remote
from .remote import RemoteComponent, RemoteLost, RemoteNotFound
from .telemetry import TelemetryPublisher

__all__ = ["RemoteComponent", "RemoteLost", "RemoteNotFound", "TelemetryPublisher",
           "connect_remote", "remote_from_scenario", "spawn_remote"]
