"""Hardware in the loop: devices on their own clock, seen by the master through a proxy.

* :mod:`~cosim.device.protocol` - the device protocol v1 (SAMPLE, COMMAND, INFO
  over the bus codec; flags; the variable list), docs/device_protocol.md
* :mod:`~cosim.device.clock` - the injectable monotonic clock (tests use a fake one)
* :mod:`~cosim.device.samples` - the proxy's sample buffer: latest, age, gaps, duplicates
* :mod:`~cosim.device.proxy` - :class:`HardwareProxy`, the component the master steps
* :mod:`~cosim.device.link` - the proxy's Zenoh side (commands out, samples in,
  liveliness, the master's e-stop listener)
* :mod:`~cosim.device.bridge` - :class:`DeviceBridge`, ``cosim device``: the process
  next to the hardware, its watchdog, command limits and e-stop
* :mod:`~cosim.device.driver` - the driver interface and the entry-point group
  ``cosim.device_drivers``; :mod:`~cosim.device.emulated` and
  :mod:`~cosim.device.udp` are the shipped drivers
* :mod:`~cosim.device.deploy` - the scenario hook for ``proxy:``
"""
