name: case1_100hz
description: >
  Case 1 as the study ran it: the force controller and the observer are a digital
  target at 100 Hz (step 0.01 s, sampled: sample at t, output held from t, no
  computation delay), the winch, line, oscillator and force ring at 1 kHz.  Reference,
  plant and noise as in case1_steps.yaml (a 5 N +- 1 N, 4 s sine held every 2, 0.5,
  0.25, 0.1, 0.05, 0.01 s).  In each sample the controller runs first (it uses the
  observer's estimate for t, predicted in the previous sample), then the observer
  (its model copy is driven over [t, t + 10 ms] by the command just computed, the one
  the winch gets); in the other order the copy would run one command behind.
  Gains: the 1 kHz kp = 7 V/N and omega_o = 60 rad/s settle the 1.4 N steps in
  0.168 s here; swept kp 5..8 V/N, omega_o 20..100 rad/s against this file's
  expectations: kp = 5.5 V/N, ki = kd = 0, omega_o = 30 rad/s.  The 1.4 N steps
  settle (2 % band, true tension) in 0.117 s (the study's rig: 0.15 s), the 0.5 s
  hold's steps (5 %) in 0.091 s.  What 100 Hz costs: the observer injects one noisy
  sample per 10 ms, so its estimate carries 8.6 mN of noise instead of 3.2 mN and the
  tension 6.8 mN instead of 2.0 mN (standard deviations of f_hat - T and of T,
  6.5-7.9 s); the 0.08-0.4 N steps of the 0.25 s hold then do not all stay inside a
  5 % band (4-19 mN) and are judged by RMS error.
start: 0.0
stop: 28.0
base_step: 0.001
algorithm: gauss-seidel
order: [wave, ref, winch, vessel, ring, ctrl, observer]
components:
  wave:
    type: wave_sine
    parameters: {amplitude: 0.0}
  ref:
    type: zoh_sine
    parameters: {bias: 5.0, amplitude: 1.0, period: 4.0, phase: 0.7853981633974483, sample_time: 2.0}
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
    step: 0.01
    sampled: true
    parameters: {parameter_set: datasheet, m: 0.0, k1: 50.0, x0: 0.8, y0: 0.3, omega_o: 30.0}
  ctrl:
    type: force_controller
    step: 0.01
    sampled: true
    parameters: {kp: 5.5, ki: 0.0, kd: 0.0}
connections:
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
events:
  - {at: 8.0, target: ref.sample_time, set: 0.5}
  - {at: 12.0, target: ref.sample_time, set: 0.25}
  - {at: 16.0, target: ref.sample_time, set: 0.1}
  - {at: 20.0, target: ref.sample_time, set: 0.05}
  - {at: 24.0, target: ref.sample_time, set: 0.01}
record:
  variables: [ref.y, vessel.T, ring.f_meas, observer.f_hat, wave.z, ctrl.u, winch.speed, winch.i]
expect:
  - {name: "settling, 2 s hold (study: 0.15 s)", metric: settling_time, signal: vessel.T, reference: ref.y, window: [1.5, 7.99], band: 0.02, max: 0.15}
  - {name: "settling, 0.5 s hold", metric: settling_time, signal: vessel.T, reference: ref.y, window: [8.2, 11.99], band: 0.05, max: 0.15}
  - {name: "tracking, 0.25 s hold", metric: rms_error, signal: vessel.T, reference: ref.y, window: [12.1, 15.99], max: 0.1}
  - {name: "tracking, 0.1 s hold", metric: rms_error, signal: vessel.T, reference: ref.y, window: [16.5, 19.99], max: 0.1}
  - {name: "tracking, 0.05 s hold", metric: rms_error, signal: vessel.T, reference: ref.y, window: [20.5, 23.99], max: 0.06}
  - {name: "tracking, 0.01 s hold", metric: rms_error, signal: vessel.T, reference: ref.y, window: [24.5, 28.0], max: 0.04}
  - {name: "line never pushes", metric: min, signal: vessel.T, min: 0.0}
plot:
  title: "Case 1: piecewise-constant reference (ZOH of a sine at 2, 0.5, 0.25, 0.1, 0.05, 0.01 s)"
  panels:
    - {title: Force, ylabel: N, signals: [ref.y, ring.f_meas, observer.f_hat, vessel.T]}
    - {title: Heave, ylabel: m, signals: [wave.z]}
    - {title: Tracking error, ylabel: N, error: [vessel.T, ref.y]}
