name: case2_100hz
description: >
  Case 2 as the study ran it: force controller and observer a digital target at
  100 Hz (step 0.01 s, sampled: sample at t, output held from t, no computation
  delay; the controller first in each sample, then the observer, as in
  case1_100hz.yaml), mass, line, winch and force ring at 1 kHz.  Plant, references
  and heave as in case2_mass.yaml.  Gains: the 1 kHz kp = 3 V/N brings the line to
  0.29 N on the downward steps at 100 Hz (kp = 2.75: 0.76 N), so kp = 2.5 V/N (min
  tension 1.2 N), ki = kd = 0, output low-pass 50 ms, observer omega_o = 2 rad/s,
  heave-velocity feedforward 10.386 V/(m/s) as at 1 kHz.  The piecewise-constant
  steps settle (5 % band) in 0.51 s and the bias step in 0.72 s, against the study's
  rig's 0.95 s and 1.2 s.
start: 0.0
stop: 26.0
base_step: 0.001
algorithm: gauss-seidel
order: [wave, ffg, zoh, osc, ref, winch, vessel, ring, ctrl, observer, net]
components:
  wave:
    type: wave_sine
    parameters: {amplitude: 0.057, period: 10.0, bias: 0.5}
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
    step: 0.01
    sampled: true
    parameters: {parameter_set: datasheet, m: 0.64, k1: 50.0, x0: 1.0, y0: 0.3, omega_o: 2.0}
  ctrl:
    type: force_controller
    step: 0.01
    sampled: true
    parameters: {kp: 2.5, ki: 0.0, kd: 0.0, tu_filter: 0.05}
connections:
  - wave.z -> vessel.z_osc
  - wave.z -> observer.z_meas
  - winch.l_w -> vessel.l_w
  - winch.v_w -> vessel.v_w
  - vessel.T -> winch.T
  - vessel.T -> ring.f
  - ring.f_meas -> observer.f_meas
  - zoh.y -> ref.u1
  - osc.y -> ref.u2
  - ref.y -> ctrl.f_ref
  - wave.dz -> ffg.u
  - ffg.y -> ctrl.u_ff
  - vessel.T -> net.u1
  - osc.y -> net.u2
  - observer.f_hat -> ctrl.f_fb
  - ctrl.u -> winch.u
  - ctrl.u -> observer.u
record:
  variables: [zoh.y, osc.y, net.y, ref.y, vessel.x, vessel.T, ring.f_meas, observer.f_hat, wave.z, ctrl.u, winch.speed, winch.i]
expect:
  - {name: "settling, piecewise-constant steps (study: 0.95 s)", metric: settling_time, signal: vessel.T, reference: ref.y, window: [1.5, 13.99], band: 0.05, max: 0.95}
  - {name: "settling after the bias step (study: 1.2 s)", metric: settling_time, signal: net.y, reference: zoh.y, window: [19.5, 26.0], band: 0.05, max: 1.2}
  - {name: "tracking RMS, sine part", metric: rms_error, signal: vessel.T, reference: ref.y, window: [15, 19.9], max: 0.15}
  - {name: "line never slack", metric: min, signal: vessel.T, window: [0.5, 26], min: 0.5}
plot:
  title: "Case 2 (0.64 kg mass): piecewise-constant and bias-step references, 10 s heave"
  panels:
    - {title: Force, ylabel: N, signals: [ref.y, ring.f_meas, observer.f_hat, vessel.T]}
    - {title: Heave, ylabel: m, signals: [wave.heave]}
    - {title: Tracking error, ylabel: N, error: [vessel.T, ref.y]}
