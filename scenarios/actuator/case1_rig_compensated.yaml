name: actuator_case1_rig_compensated
description: >
  actuator_case1_rig with the force reference advanced by the rig's identified lag:
  a poly_predictor (order 2) predicts ref.y 31 ms ahead (the lag 24.2 ms + delay
  6.6 ms fitted by 'cosim bench actuator scenarios/actuator/case1_rig.yaml') and feeds
  that to the controller.  The benchmark still compares ring.f_meas with ref.y: the
  phase lag at 2 Hz falls from 21.7 deg to about 1 deg (goal: within 5 deg up to 2 Hz).
start: 0.0
stop: 32.0
base_step: 0.001
algorithm: gauss-seidel
order: [wave, ref, lead, winch, vessel, ring, observer, ctrl, est]
components:
  wave:
    type: wave_sine
    parameters: {amplitude: 0.0}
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
  lead:
    type: poly_predictor      # the force reference advanced by the rig's identified lag
    parameters: {order: 2, delay: 0.031}
  est:
    type: delay_estimator     # online: measured force behind the reference, 2 s window
    parameters: {window: 2.0, max_delay: 0.1, update_every: 10}
connections:
  - ref.y -> est.ref
  - ring.f_meas -> est.meas
  - wave.z -> vessel.z_osc
  - wave.z -> observer.z_meas
  - winch.l_w -> vessel.l_w
  - winch.v_w -> vessel.v_w
  - vessel.T -> winch.T
  - vessel.T -> ring.f
  - ring.f_meas -> observer.f_meas
  - ref.y -> lead.x
  - lead.x_pred -> ctrl.f_ref
  - observer.f_hat -> ctrl.f_fb
  - ctrl.u -> winch.u
  - ctrl.u -> observer.u
record:
  variables: [ref.y, vessel.T, ring.f_meas, observer.f_hat, ctrl.u, est.delay, est.rho]
expect:
  - {name: "line never pushes", metric: min, signal: vessel.T, min: 0.0}
  - {name: "online delay estimate (s), compensated", metric: max, signal: est.delay, window: [4.0, 32.0], max: 0.003}
