name: case1_bias_step
description: >
  Case 1 (no mass), no heave.  Sinusoidal force reference 0.5 N amplitude, 4 s period,
  whose bias steps 5 -> 6 N at 5 s and back to 5 N at 10 s (the study's "sinusoidal
  reference with a step in its bias", 0.12 s on the rig).  The reference is built from
  two sources: ``bias`` (piecewise constant) + ``wave_ref`` (the sine), summed in
  ``ref``; ``net`` = vessel.T - wave_ref.y is the tension without the sine part, so the
  settling time of ``net.y`` against ``bias.y`` is the settling after the bias step.

  Gains: the retuned case 1 set (kp = 7 V/N, ki = kd = 0, omega_o = 60 rad/s; see
  case1_steps.yaml; rig gains not converted).  The P loop on an integrating plant
  tracks the sine with a lag error of A w / (4.8 kp) = 0.023 N, 2.3 % of the 1 N step,
  so the band is 5 %.  Force ring: 0.02 N white noise, 1 mV ADC step.
start: 0.0
stop: 15.0
base_step: 0.001
algorithm: gauss-seidel
order: [wave, bias, wave_ref, ref, winch, vessel, ring, observer, ctrl, net]
components:
  wave:
    type: wave_sine
    parameters: {amplitude: 0.0}
  bias:
    type: step
    parameters: {initial: 5.0, final: 6.0, step_time: 5.0}
  wave_ref:
    type: sine
    parameters: {bias: 0.0, amplitude: 0.5, period: 4.0}
  ref:
    type: sum
    parameters: {a: 1.0, b: 1.0}
  net:
    type: sum
    parameters: {a: 1.0, b: -1.0}
  winch:
    type: motor_winch
    # about 5.0 N at the start: T = k1 k_line / (k1 + k_line) (x0 + l_w - z - y0)
    parameters: {parameter_set: datasheet, l_start: 0.1003}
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
  - bias.y -> ref.u1
  - wave_ref.y -> ref.u2
  - ref.y -> ctrl.f_ref
  - vessel.T -> net.u1
  - wave_ref.y -> net.u2
  - observer.f_hat -> ctrl.f_fb
  - ctrl.u -> winch.u
  - ctrl.u -> observer.u
events:
  - {at: 10.0, target: bias.final, set: 5.0}
record:
  variables: [bias.y, net.y, ref.y, vessel.T, ring.f_meas, observer.f_hat, wave.z, ctrl.u, winch.speed, winch.i]
expect:
  - {name: "settling after the bias step up", metric: settling_time, signal: net.y, reference: bias.y, window: [4.5, 9.99], band: 0.05, max: 0.15}
  - {name: "settling after the bias step down", metric: settling_time, signal: net.y, reference: bias.y, window: [9.5, 15.0], band: 0.05, max: 0.15}
  - {name: "tracking RMS", metric: rms_error, signal: vessel.T, reference: ref.y, window: [1, 15], max: 0.1}
  - {name: "line never pushes", metric: min, signal: vessel.T, min: 0.0}
plot:
  title: "Case 1: sinusoidal reference with bias steps"
  panels:
    - {title: Force, ylabel: N, signals: [ref.y, ring.f_meas, observer.f_hat, vessel.T]}
    - {title: Heave, ylabel: m, signals: [wave.z]}
    - {title: Tracking error, ylabel: N, error: [vessel.T, ref.y]}
