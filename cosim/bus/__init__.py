"""The cosim bus: components in their own processes and hosts over Eclipse Zenoh.

* :mod:`~cosim.bus.keys` - versioned key layout ``cosim/v1/<run>/<component>/...``
* :mod:`~cosim.bus.codec` - binary messages (44-byte header + float64 array, never pickle)
* :mod:`~cosim.bus.session` - sessions: loopback peer by default, router, config files, auth
* :mod:`~cosim.bus.server` - ``cosim serve``: one component on the bus
* :mod:`~cosim.bus.remote` - :class:`RemoteComponent`, the master's view of a served one
* :mod:`~cosim.bus.deploy` - spawned servers, shared sessions, :func:`remote_from_scenario`
* :mod:`~cosim.bus.telemetry` - :class:`TelemetryPublisher` observer and ``cosim monitor``

Lockstep: the master's ``do_step`` puts one STEP (t, dt, inputs) on ``.../in``
and blocks until the OUTPUTS with the same sequence number arrive on
``.../out`` (pub/sub both ways; it measured faster than query/reply). Lifecycle
calls are CTL/REPLY pairs on ``.../ctl`` and ``.../state``. A lost or
duplicated message, a server that dies (its liveliness token goes) or stops
answering (``timeout``) raise :class:`RemoteLost` (``cosim run`` exit 4); a
server that is not there at start raises :class:`RemoteNotFound`, a located
``UserError`` when it comes from a scenario. Security: examples/zenoh/.
"""

from .deploy import connect_remote, remote_from_scenario, spawn_remote
from .remote import RemoteComponent, RemoteLost, RemoteNotFound
from .telemetry import TelemetryPublisher

__all__ = ["RemoteComponent", "RemoteLost", "RemoteNotFound", "TelemetryPublisher",
           "connect_remote", "remote_from_scenario", "spawn_remote"]
