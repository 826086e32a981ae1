name: case1_moordyn_irregular
description: >
  Case 1 with the live MoorDyn line (as case1_moordyn.yaml) for an irregular heave:
  JONSWAP-like, Hs 5.7 m / Tp 13 s full scale, seed 7, made by
  tools/data/make_irregular_heave.py (scenarios/mooring/irregular_heave_1to70.csv,
  read by wave_sine's file input).  Alongside, not in the loop, the lookup table made
  by 'cosim mooring table' from the same line for the study's sinusoid
  (cosim/models/data/mooring_table_moordyn_1to70.csv) is fed the same heave: for this
  motion it is wrong, and the "table error" expectation records by how much against
  the live line (it is right for its own sinusoid: see case1_moordyn.yaml).
  Limits hold the measured behaviour with a margin (deterministic: fixed seed, fixed
  noise seed).
start: 0.0
stop: 30.0
base_step: 0.001
algorithm: gauss-seidel
order: [wave, mooring, table, winch, vessel, ring, observer, ctrl]
components:
  wave:
    type: wave_sine
    parameters: {file: mooring/irregular_heave_1to70.csv, bias: 0.5}
  mooring:
    type: moordyn_mooring
    parameters: {file: mooring/fpso_line.txt, scale: 70.0, rho_ratio: 1.025}
  table:
    type: lookup_mooring
    parameters: {file: ../cosim/models/data/mooring_table_moordyn_1to70.csv}
  winch:
    type: motor_winch
    # 4.98 N at the start (the line's vertical pull at rest):
    # T = k1 k_line / (k1 + k_line) (x0 + l_w - z - y0)
    parameters: {parameter_set: datasheet, l_start: 0.0998}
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
  - wave.heave -> mooring.heave
  - wave.heave -> table.heave
  - wave.heave_rate -> table.heave_rate
  - mooring.f_ref -> ctrl.f_ref
  - observer.f_hat -> ctrl.f_fb
  - ctrl.u -> winch.u
  - ctrl.u -> observer.u
record:
  variables: [table.f_ref, mooring.f_ref, mooring.T1, mooring.fx, wave.heave, vessel.T, ring.f_meas, observer.f_hat, wave.z, ctrl.u, winch.speed, winch.i]
expect:
  # measured 0.219 / 0.672 N (tracking), 1.22 N (table error RMS), live force 2.45-7.70 N
  - {name: "tracking RMS", metric: rms_error, signal: vessel.T, reference: mooring.f_ref, window: [2, 30], max: 0.3}
  - {name: "tracking max", metric: max_error, signal: vessel.T, reference: mooring.f_ref, window: [2, 30], max: 0.9}
  - {name: "table error vs live line (RMS)", metric: rms_error, signal: table.f_ref, reference: mooring.f_ref, window: [2, 30], min: 0.9}
  - {name: "live line force up", metric: max, signal: mooring.f_ref, window: [2, 30], min: 7.2}
  - {name: "live line force down", metric: min, signal: mooring.f_ref, window: [2, 30], max: 2.9}
  - {name: "line never pushes", metric: min, signal: vessel.T, min: 0.0}
plot:
  title: "Case 1: MoorDyn line in the loop, irregular heave (JONSWAP-like, seed 7)"
  window: [0, 30]
  panels:
    - title: Line force
      ylabel: N
      signals: [mooring.f_ref, table.f_ref, ring.f_meas, observer.f_hat, vessel.T]
      labels: {mooring.f_ref: "reference (MoorDyn line)", table.f_ref: "lookup table (not in the loop)", ring.f_meas: "measured (force ring)",
               observer.f_hat: "estimated (observer)", vessel.T: "true line tension"}
    - title: Heave of the oscillator
      ylabel: m
      signals: [wave.heave]
      labels: {wave.heave: "heave (up positive)"}
    - title: Tracking error
      ylabel: N
      error: [vessel.T, mooring.f_ref]
      labels: {error: "true tension - reference"}
