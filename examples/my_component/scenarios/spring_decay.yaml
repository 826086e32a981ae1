name: spring_decay
description: >
  Free decay of the template spring_mass component (from the my-cosim-component
  package): m = 2 kg, k = 200 N/m, c = 4 N s/m, released from z0 = 0.1 m under a
  constant 0 N force.  Natural period 2 pi sqrt(m/k) = 0.628 s, damping ratio 0.1.
start: 0.0
stop: 2.0
base_step: 0.001
algorithm: jacobi
components:
  load:
    type: constant
    parameters: {value: 0.0}
  body:
    type: spring_mass
    parameters: {m: 2.0, k: 200.0, c: 4.0, z0: 0.1}
connections:
  - load.y -> body.f_ext
record:
  format: csv
