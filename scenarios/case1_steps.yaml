name: case1_steps
description: >
  Case 1 (no mass: force ring on the oscillator, spring k1 = 50 N/m and a stiff line
  down to the winch), no heave.  Piecewise-constant force reference: a 5 N +- 1 N sine
  of 4 s period sampled and held (zero-order hold) every 2 s (0-8 s), 0.5 s (8-12 s),
  0.25 s (12-16 s), 0.1 s (16-20 s), 0.05 s (20-24 s) and 0.01 s (24-28 s).  Phase
  pi/4 so that the 2 s hold gives a +-0.71 N square wave.

  Gains (retuned, not converted: the rig's kp = 11, ki = 3, kd = 0.02 and observer
  K1..K4 are in the rig's own units, which MODELS.md does not define).  With the
  observer's rigid-line model the loop controller -> f_hat is an integrator,
  f_hat' = K Kp u with K Kp = k1 r / N * 988.63 rpm/V = 4.8 N/(V s); kp = 7 V/N puts the
  closed loop at 34 rad/s (first order, settling to 2 % in ~0.12 s; kp = 8 overshoots
  14 % on 1.4 N downward steps, where the 2.2 A current limit brakes the paying-out drum
  against the line tension); ki = 0 because the
  plant integrates already (an integral adds overshoot and a slow tail, and the
  observer removes the model's offsets); observer omega_o = 60 rad/s.
  Force ring: 0.02 N white noise, 1 mV ADC step.  Settling times are measured on the
  true line tension (vessel.T), 2 % band for the 1.4 N steps of the 2 s hold and 5 % for
  the 0.3-0.8 N steps of the faster holds (2 % of 0.29 N is 6 mN, the level of the
  noise the observer passes on); faster holds are judged by RMS tracking error.
start: 0.0
stop: 28.0
base_step: 0.001
algorithm: gauss-seidel
order: [wave, ref, winch, vessel, ring, observer, ctrl]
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
    parameters: {parameter_set: datasheet, m: 0.0, k1: 50.0, x0: 0.8, y0: 0.3, omega_o: 60.0}
  ctrl:
    type: force_controller
    parameters: {kp: 7.0, ki: 0.0, kd: 0.0}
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
  - {name: "settling, 2 s hold", metric: settling_time, signal: vessel.T, reference: ref.y, window: [1.5, 7.99], band: 0.02, max: 0.15}
  - {name: "settling, 0.5 s hold", metric: settling_time, signal: vessel.T, reference: ref.y, window: [8.2, 11.99], band: 0.05, max: 0.15}
  - {name: "settling, 0.25 s hold", metric: settling_time, signal: vessel.T, reference: ref.y, window: [12.1, 15.99], band: 0.05, max: 0.15}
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
