name: case1_moordyn
description: >
  Case 1 with the mooring simulator in the loop: the oscillator heaves 0.057 m at
  1.55 s (4 m / 13 s full scale at 1:70) and a live MoorDyn line (scenarios/mooring/
  fpso_line.txt: one FPSO line in 2000 m water, computed at full scale behind the
  Froude interface, scale 70, sea/basin density 1.025) turns the heave into the line-force
  reference; the force controller and the winch must actuate it.  Unlike the lookup
  table the force is right for any heave, not only this one.  The line's vertical
  pull is 4.98 N at rest (1.75 MN full scale); the heave makes it swing about
  3.2-6.7 N (top tension 1.2-2.5 MN full scale), mostly drag and inertia of the line:
  the quasi-static catenary moves only ~0.03 N over 4 m of heave.

  Expectations: the tracking error is about 0.3 N RMS, three times case1_lookup's:
  the P-only controller (kp = 7 V/N) leaves the spring's heave disturbance k1 z
  uncorrected, and the live line's force is not in phase with the heave as the table's
  is.  The limits hold that measured behaviour (0.296 N RMS, 0.427 N max,
  deterministic) with a margin; retuning the loop for the live line is open.  The
  lookup table made by 'cosim mooring table' for this motion runs alongside (not in
  the loop): 0.040 N RMS from the live line here, 1.22 N for the irregular heave of
  case1_moordyn_irregular.yaml.

  Rig and gains as case1_lookup.yaml (kp = 7 V/N, observer omega_o = 60 rad/s).
start: 0.0
stop: 20.0
base_step: 0.001
algorithm: gauss-seidel
order: [wave, mooring, table, winch, vessel, ring, observer, ctrl]
components:
  wave:
    type: wave_sine
    parameters: {amplitude: 0.057, period: 1.55, bias: 0.5}
  mooring:
    type: moordyn_mooring
    parameters: {file: mooring/fpso_line.txt, scale: 70.0, rho_ratio: 1.025}
  table:      # not in the loop: the table 'cosim mooring table' made for this motion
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
  - {name: "tracking RMS", metric: rms_error, signal: vessel.T, reference: mooring.f_ref, window: [2, 20], max: 0.35}
  - {name: "tracking max", metric: max_error, signal: vessel.T, reference: mooring.f_ref, window: [2, 20], max: 0.5}
  - {name: "table error vs live line (RMS)", metric: rms_error, signal: table.f_ref, reference: mooring.f_ref, window: [2, 20], max: 0.06}
  - {name: "live line force swings up", metric: max, signal: mooring.f_ref, window: [2, 20], min: 6.4}
  - {name: "live line force swings down", metric: min, signal: mooring.f_ref, window: [2, 20], max: 3.5}
  - {name: "line never pushes", metric: min, signal: vessel.T, min: 0.0}
plot:
  title: "Case 1: MoorDyn line in the loop, heave 0.057 m / 1.55 s"
  window: [0, 10]
  panels:
    - title: Line force
      ylabel: N
      signals: [mooring.f_ref, ring.f_meas, observer.f_hat, vessel.T]
      labels: {mooring.f_ref: "reference (MoorDyn line)", ring.f_meas: "measured (force ring)",
               observer.f_hat: "estimated (observer)", vessel.T: "true line tension"}
    - title: Heave of the oscillator
      ylabel: m
      signals: [wave.heave]
      labels: {wave.heave: "heave (up positive)"}
    - title: Tracking error
      ylabel: N
      error: [vessel.T, mooring.f_ref]
      labels: {error: "true tension - reference"}
