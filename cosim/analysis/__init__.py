"""Identification and tuning tools for the hybrid-testing rig (issue 6).

Library functions, each also a ``cosim`` subcommand (:mod:`cosim.analysis.cli`),
all with ``--json`` and ``--plot FILE.png`` (measured vs model):

* :mod:`~cosim.analysis.data` - CSV/parquet reader with located errors (shared),
* :mod:`~cosim.analysis.p1z` - ``cosim identify p1z DATA.csv``: one-pole-one-zero
  target-speed model, fitted on the first half, fit % on the second,
* :mod:`~cosim.analysis.motor` - ``cosim identify motor DATA.csv``: grey-box DC motor
  + speed loop (output error, scipy least_squares, std from the Jacobian),
* :mod:`~cosim.analysis.calibration` - ``cosim calibrate force-ring DATA.csv``,
* :mod:`~cosim.analysis.lqr_pid` - ``cosim tune lqr-pid --motor datasheet|identified|FILE``,
* :mod:`~cosim.analysis.observer` - ``cosim tune observer`` (pole placement or Kalman),
* :mod:`~cosim.analysis.tuning` - ``cosim tune controller SCENARIO.yaml``,
* :mod:`~cosim.analysis.synthetic` - synthetic winch data to try the estimators.

SI units unless a column or option name says otherwise (the p1z gain is in the
data's units, e.g. rpm/V).
"""
