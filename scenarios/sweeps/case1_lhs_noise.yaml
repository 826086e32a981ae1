name: case1_lhs_noise
description: >
  Case 1: Latin-hypercube sample of the controller gain kp (V/N), the observer
  bandwidth omega_o (rad/s) and the force ring's noise level (N), each case with its
  own noise seed; 2 s hold and 0.5 s hold (stop 12 s), judged by the settling times (2 %
  band on the 1.4 N steps, 5 % on the 0.5 s hold) as in case1_steps; the RMS tracking
  error is collected.
scenario: ../case1_steps.yaml
set:
  stop: 12.0
  expect: []
latin_hypercube:
  samples: 24
  seed: 7
  ranges:
    ctrl.kp: [4.0, 10.0]
    observer.omega_o: [20.0, 120.0]
    ring.noise_std: [0.0, 0.05]
    ring.seed: [1, 1000]
  integer: [ring.seed]
metrics:
  - {name: settling, metric: settling_time, signal: vessel.T, reference: ref.y, window: [2.0, 3.99], band: 0.02, max: 0.15}
  - {name: settling 0.5 s hold, metric: settling_time, signal: vessel.T, reference: ref.y, window: [8.2, 11.99], band: 0.05, max: 0.15}
  - {name: rms error, metric: rms_error, signal: vessel.T, reference: ref.y, window: [0.5, 12.0]}
timeout: 120
