# Small case-1 rig loop (no mass, no heave) for the tuning tests: a force step.
name: analysis_case1_step
start: 0.0
stop: 1.2
base_step: 0.001
algorithm: gauss-seidel
order: [wave, ref, winch, vessel, ring, observer, ctrl]
components:
  wave: {type: wave_sine, parameters: {amplitude: 0.0, period: 1.55}}
  ref: {type: step, parameters: {initial: 3.0, final: 6.0, step_time: 0.3}}
  winch: {type: motor_winch, parameters: {parameter_set: identified, l_start: 0.06}}
  vessel: {type: heave_vessel, parameters: {m: 0.0}}
  ring: {type: force_ring, parameters: {noise_std: 0.02, seed: 1}}
  observer: {type: force_observer, parameters: {parameter_set: identified, m: 0.0}}
  ctrl: {type: force_controller, parameters: {kp: 0.05, ki: 2.0, kd: 0.0}, step: 0.01}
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
expect:
  - {metric: settling_time, signal: vessel.T, reference: ref.y, window: [0.3, 1.2], max: 0.5}
