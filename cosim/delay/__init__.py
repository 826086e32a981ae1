"""Loop delay: measure it, inject it, compensate it (issue 13).

Components (registered on import, like :mod:`cosim.models`):

* ``pure_delay`` (:mod:`.transport`): y(t) = u(t - delay), fractional delays by linear
  interpolation between samples;
* ``first_order_lag`` (:mod:`.transport`): T dy/dt + y = u, exact for a piecewise linear u;
  ``lead_lag``: its band-limited inverse (1 + s T) / (1 + s T_f), a feedforward;
* ``multisine`` (:mod:`.multisine`): sum of sines at whole harmonics of a period, seeded
  random phases (the actuator benchmark's reference);
* ``delay_estimator`` (:mod:`.estimator`): online delay from a reference to a measured
  signal by cross-correlation over a sliding window;
* ``poly_predictor`` (:mod:`.predictor`): polynomial extrapolation (order 1-3) of a
  motion ahead by a configured or estimated delay; ``model_predictor``: the same by
  the body's linear heave model propagated exactly (matrix exponential);
* ``energy_monitor`` (:mod:`.energy`): energy a delayed force loop injects beyond the
  reference, with an alarm.

``cosim bench actuator`` (:mod:`.cli`, analysis in :mod:`cosim.analysis.actuator`) is
the actuator benchmark.
"""

from . import energy, estimator, multisine, predictor, transport  # noqa: F401  (registration)
