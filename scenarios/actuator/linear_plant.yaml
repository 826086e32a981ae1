name: actuator_linear_plant
description: >
  Actuator benchmark on a linear test plant with a known answer: a multisine force
  reference (0.2-3 Hz, 12 harmonics of 1/10 s) through a first-order lag T = 50 ms and
  a pure delay of 30 ms.  'cosim bench actuator' must find amplitude 1/sqrt(1 + (w T)^2)
  and phase -atan(w T) - w tau (tests/delay/test_actuator.py).
start: 0.0
stop: 32.0
base_step: 0.001
algorithm: gauss-seidel
order: [ref, lag, line]
components:
  ref:
    type: multisine
    parameters: {period: 10.0, f_min: 0.2, f_max: 3.0, count: 12, amplitude: 0.2, offset: 5.0, seed: 1}
  lag:
    type: first_order_lag
    parameters: {T: 0.05}
  line:
    type: pure_delay
    parameters: {delay: 0.03}
connections:
  - ref.y -> lag.u
  - lag.y -> line.u
record:
  variables: [ref.y, line.y]
