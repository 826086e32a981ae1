name: actuator_case1_rig_heave
description: >
  actuator_case1_rig with the case-1 heave motion (0.057 m, 1.55 s period, bias 0.5 m)
  during the multisine: 'cosim bench actuator ... --disturbance 0.6451612903' fits the
  wave frequency along with the excited ones, so the response matches the still rig and
  the force left at the wave frequency (disturbance rejection) is reported.  The online
  estimator projects the heave motion (est.dist = wave.z, disturbance: 1) out of the
  correlation, so under heave it reads the still rig's delay (30.4 ms; without: 0-100 ms).
start: 0.0
stop: 32.0
base_step: 0.001
algorithm: gauss-seidel
order: [wave, ref, winch, vessel, ring, observer, ctrl, est]
components:
  wave:
    type: wave_sine
    parameters: {amplitude: 0.057, period: 1.55, bias: 0.5}
  ref:
    type: multisine
    parameters: {period: 10.0, f_min: 0.1, f_max: 2.0, count: 10, amplitude: 0.1, offset: 5.0, seed: 1}
  winch:
    type: motor_winch
    # about 5.7 N at the start: T = k1 k_line / (k1 + k_line) (x0 + l_w - z - y0)
    parameters: {parameter_set: datasheet, l_start: 0.1142}
  vessel:
    type: heave_vessel
    parameters: {m: 0.0, k1: 50.0, x0: 0.8, y0: 0.3}
  ring:
    type: force_ring
    parameters: {noise_std: 0.02, quantization: 0.001, seed: 1}
  observer:
    type: force_observer
    parameters: {parameter_set: datasheet, m: 0.0, k1: 50.0, x0: 0.8, y0: 0.3, omega_o: 60.0}
  ctrl:
    type: force_controller
    parameters: {kp: 7.0, ki: 0.0, kd: 0.0}
  est:
    type: delay_estimator     # online: measured force behind the reference, 2 s window,
    parameters: {window: 2.0, max_delay: 0.1, update_every: 10, disturbance: 1}  # heave out
connections:
  - ref.y -> est.ref
  - wave.z -> est.dist
  - ring.f_meas -> est.meas
  - wave.z -> vessel.z_osc
  - wave.z -> observer.z_meas
  - winch.l_w -> vessel.l_w
  - winch.v_w -> vessel.v_w
  - vessel.T -> winch.T
  - vessel.T -> ring.f
  - ring.f_meas -> observer.f_meas
  - ref.y -> ctrl.f_ref
  - observer.f_hat -> ctrl.f_fb
  - ctrl.u -> winch.u
  - ctrl.u -> observer.u
record:
  variables: [ref.y, vessel.T, ring.f_meas, observer.f_hat, ctrl.u, est.delay, est.rho]
expect:
  - {name: "line never pushes", metric: min, signal: vessel.T, min: 0.0}
  # the still rig (case1_rig.yaml) reads 30.4 ms: within 1 ms of it under heave
  - {name: "online delay estimate (s), heave projected out", metric: mean, signal: est.delay, window: [4.0, 32.0], min: 0.0294, max: 0.0314}
  - {name: "online delay estimate never wanders (s)", metric: max, signal: est.delay, window: [4.0, 32.0], max: 0.0324}
  - {name: "online delay estimate never wanders, low side (s)", metric: min, signal: est.delay, window: [4.0, 32.0], min: 0.0284}
