"""Identification and tuning tools for the hybrid-testing rig (issue 6).

Library functions, each also a ``cosim`` subcommand (:mod:`cosim.analysis.cli`):

* :mod:`~cosim.analysis.data` - CSV/parquet reader with located errors,
* :mod:`~cosim.analysis.p1z` - one-pole-one-zero target-speed model fit,
* :mod:`~cosim.analysis.motor` - grey-box DC motor + speed-loop estimation,
* :mod:`~cosim.analysis.calibration` - force-ring linear calibration,
* :mod:`~cosim.analysis.lqr_pid` - Yu & Hwang LQR-PID design of the speed loop,
* :mod:`~cosim.analysis.observer` - force observer gains (poles or Kalman),
* :mod:`~cosim.analysis.tuning` - force-controller gain optimisation on a scenario.

SI units unless a column or option name says otherwise.
"""
