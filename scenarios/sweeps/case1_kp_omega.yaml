name: case1_kp_omega
description: >
  Case 1 (force ring on the spring, no heave): controller gain kp (V/N) against the
  observer bandwidth omega_o (rad/s), on the first 2 s hold of the ZOH reference
  (stop 4 s), judged by the settling time on the true line tension and the RMS
  tracking error.
scenario: ../case1_steps.yaml
set:
  stop: 4.0
  expect: []
grid:
  ctrl.kp: [4.0, 6.0, 8.0, 10.0]
  observer.omega_o: [20.0, 40.0, 60.0, 90.0]
metrics:
  - {name: settling, metric: settling_time, signal: vessel.T, reference: ref.y, window: [2.0, 3.99], band: 0.02, max: 0.15}
  - {name: rms error, metric: rms_error, signal: vessel.T, reference: ref.y, window: [0.5, 4.0]}
  - {name: peak u, metric: max, signal: ctrl.u}
timeout: 120
