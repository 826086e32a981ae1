name: case1_fmu
description: >
  Case 1 rig (no mass, oscillator heave 0.057 m / 1.55 s, constant 5 N force reference)
  with the plant - vessel (spring + line) and motor-winch - as the shipped C FMUs
  (FMI 2.0 CS, built by `python tools/build_fmus.py`). Same wiring, order and
  parameters as the native rig (cosim/models/rig.py); tests/fmi/test_fmi_scenario.py
  runs it against the same scenario with the native types and requires equal results.
start: 0.0
stop: 5.0
base_step: 0.001
algorithm: gauss-seidel
order: [wave, ref, winch, vessel, ring, observer, ctrl]
components:
  wave:
    type: wave_sine
    parameters: {amplitude: 0.057, period: 1.55}
  ref:
    type: constant
    parameters: {value: 5.0}
  winch:
    fmu: ../fmus/build/motor_winch.fmu
  vessel:
    fmu: ../fmus/build/heave_vessel.fmu
    parameters: {m: 0.0}
  ring:
    type: force_ring
  observer:
    type: force_observer
    parameters: {m: 0.0}
  ctrl:
    type: force_controller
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
record:
  variables: [ref.y, ring.f_meas, observer.f_hat, vessel.T, vessel.x, wave.z, ctrl.u, winch.l_w, winch.i]
expect:
  - {metric: rms_error, signal: ring.f_meas, reference: ref.y, window: [1, 5], max: 0.5}
plot:
  title: Case 1 with the plant as FMUs
  panels:
    - {title: Force, ylabel: N, signals: [ref.y, ring.f_meas, observer.f_hat]}
    - {title: Heave, ylabel: m, signals: [wave.z]}
    - {title: Tracking error, ylabel: N, error: [ring.f_meas, ref.y]}
