name: case2_delay_compensated
description: >
  case2_delay.yaml (20 ms on the measured heave) with a fixed compensation: a
  poly_predictor (order 2) predicts wave.z and wave.dz 20 ms ahead before the delay
  (the delay known, e.g. from the proxy's loop_delay; tau ramps in at 0.02 s/s).
start: 0.0
stop: 26.0
base_step: 0.001
algorithm: gauss-seidel
order: [wave, pred, link_z, link_dz, ffg, zoh, osc, ref, winch, vessel, ring, observer, ctrl, net]
components:
  wave:
    type: wave_sine
    parameters: {amplitude: 0.057, period: 10.0, bias: 0.5}
  pred:
    type: poly_predictor      # heave and its rate predicted 20 ms ahead (order 2, fixed)
    parameters: {order: 2, delay: 0.02, max_tau_rate: 0.02}
  link_z:
    type: pure_delay          # the loop delay: the measured heave reaches the controller late
    parameters: {delay: 0.02}
  link_dz:
    type: pure_delay          # ... and its rate (the feedforward's input)
    parameters: {delay: 0.02}
  zoh:
    type: zoh_sine
    parameters: {bias: 5.0, amplitude: 1.0, period: 4.0, phase: 0.7853981633974483, sample_time: 2.0,
                 amplitude_change_time: 14.0, amplitude_after: 0.0, bias_change_time: 20.0, bias_after: 6.0}
  ffg:
    type: gain
    parameters: {k: 10.386}
  osc:
    type: sine
    parameters: {bias: 0.0, amplitude: 0.0, period: 10.0, amplitude_change_time: 15.0, amplitude_after: 0.5}
  ref:
    type: sum
    parameters: {a: 1.0, b: 1.0}
  net:
    type: sum
    parameters: {a: 1.0, b: -1.0}
  winch:
    type: motor_winch
    # about 5.7 N at the start: T = k1 (x0 + l_w - z - y0) - m g (stiff line)
    parameters: {parameter_set: datasheet, l_start: 0.0403}
  vessel:
    type: heave_vessel
    parameters: {m: 0.64, k1: 50.0, x0: 1.0, y0: 0.3, k_line: 2.0e4, c_line: 100.0}
  ring:
    type: force_ring
    parameters: {noise_std: 0.02, quantization: 0.001, seed: 1}
  observer:
    type: force_observer
    parameters: {parameter_set: datasheet, m: 0.64, k1: 50.0, x0: 1.0, y0: 0.3, omega_o: 2.0}
  ctrl:
    type: force_controller
    parameters: {kp: 3.0, ki: 0.0, kd: 0.0, tu_filter: 0.05}
connections:
  - wave.z -> pred.x
  - wave.dz -> pred.v
  - pred.x_pred -> link_z.u
  - pred.v_pred -> link_dz.u
  - wave.z -> vessel.z_osc
  - link_z.y -> observer.z_meas
  - winch.l_w -> vessel.l_w
  - winch.v_w -> vessel.v_w
  - vessel.T -> winch.T
  - vessel.T -> ring.f
  - ring.f_meas -> observer.f_meas
  - zoh.y -> ref.u1
  - osc.y -> ref.u2
  - ref.y -> ctrl.f_ref
  - link_dz.y -> ffg.u
  - ffg.y -> ctrl.u_ff
  - vessel.T -> net.u1
  - osc.y -> net.u2
  - observer.f_hat -> ctrl.f_fb
  - ctrl.u -> winch.u
  - ctrl.u -> observer.u
record:
  variables: [zoh.y, osc.y, net.y, ref.y, vessel.x, vessel.T, ring.f_meas, observer.f_hat, wave.z, ctrl.u, winch.speed, winch.i]
expect:
  - {name: "settling, piecewise-constant steps", metric: settling_time, signal: vessel.T, reference: ref.y, window: [1.5, 13.99], band: 0.05, max: 0.5}
  - {name: "settling after the bias step", metric: settling_time, signal: net.y, reference: zoh.y, window: [19.5, 26.0], band: 0.05, max: 0.5}
  # undelayed (case2_mass.yaml): 0.0220 N; uncompensated 0.0264 N; here 0.0220 N
  - {name: "tracking RMS, sine part", metric: rms_error, signal: vessel.T, reference: ref.y, window: [15, 19.9], max: 0.0231}
  - {name: "line never slack", metric: min, signal: vessel.T, window: [0.5, 26], min: 0.5}
