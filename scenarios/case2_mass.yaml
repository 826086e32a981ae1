name: case2_mass
description: >
  Case 2: oscillator - spring k1 = 50 N/m - 0.64 kg mass - force ring - stiff line
  (2e4 N/m, 100 N s/m) - winch, with 0.057 m heave at 10 s.  0-14 s: piecewise-constant
  reference (a 5 N +- 1 N, 4 s sine held every 2 s: +-0.71 N square steps); 14-26 s: a
  0.5 N, 10 s sine (from 15 s) on a bias that steps 5 -> 6 N at 20 s.  ``osc`` is the
  sine part (zero before 15 s), ``net`` = vessel.T - osc.y the tension without it.

  Gains, retuned for the mass (not converted from the rig's kp = 0.4, ki = 2, which are
  in rig units): kp = 3 V/N, ki = kd = 0, output low-pass 50 ms, observer omega_o =
  2 rad/s, plus heave-velocity feedforward u_ff = wave.dz / (r/N * 988.63 rpm/V) =
  10.386 V/(m/s) (block ``ffg``: the winch pays in what the oscillator moves away).
  Why so different from case 1: the line force is now k1 dl + m x'' and the stiff line
  rings the mass at 177 rad/s, so (a) the observer's injection must be slow (at
  omega_o = 10 rad/s the residual's inertia and ringing feed back and the loop
  diverges); it predicts the inertia term in its residual (f_pred); (b) the output
  filter keeps command steps from exciting the line mode and, on downward steps, from
  paying out faster than the spring can lift the mass (with 20 ms the line goes slack
  and snaps taut at ~30 N); (c) without an integrator, the P loop lags the heave's
  1.8 N/s spring-force ramp by 0.12 N - the feedforward removes it.  Settling (5 %
  band, on the true tension) is 0.45 s for the 1.4 N steps and 0.41 s for the bias
  step, against the rig's 0.95 s and 1.2 s.
start: 0.0
stop: 26.0
base_step: 0.001
algorithm: gauss-seidel
order: [wave, ffg, zoh, osc, ref, winch, vessel, ring, observer, ctrl, net]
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
    parameters: {parameter_set: datasheet, m: 0.64, k1: 50.0, x0: 1.0, y0: 0.3, omega_o: 2.0}
  ctrl:
    type: force_controller
    parameters: {kp: 3.0, ki: 0.0, kd: 0.0, tu_filter: 0.05}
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
  - {name: "settling, piecewise-constant steps", metric: settling_time, signal: vessel.T, reference: ref.y, window: [1.5, 13.99], band: 0.05, max: 0.5}
  - {name: "settling after the bias step", metric: settling_time, signal: net.y, reference: zoh.y, window: [19.5, 26.0], band: 0.05, max: 0.5}
  - {name: "tracking RMS, sine part", metric: rms_error, signal: vessel.T, reference: ref.y, window: [15, 19.9], max: 0.15}
  - {name: "line never slack", metric: min, signal: vessel.T, window: [0.5, 26], min: 0.5}
plot:
  title: "Case 2 (0.64 kg mass): piecewise-constant and bias-step references, 10 s heave"
  panels:
    - {title: Force, ylabel: N, signals: [ref.y, ring.f_meas, observer.f_hat, vessel.T]}
    - {title: Heave, ylabel: m, signals: [wave.heave]}
    - {title: Tracking error, ylabel: N, error: [vessel.T, ref.y]}
