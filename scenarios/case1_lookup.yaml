name: case1_lookup
description: >
  Case 1 (no mass: force ring on the oscillator, spring k1 = 50 N/m and a stiff line
  down to the winch).  The oscillator heaves 0.057 m at 1.55 s (4 m / 13 s full scale at
  1:70); the lookup mooring turns the measured heave and its velocity into the line-force
  reference from the hysteretic table (cosim/models/data/mooring_table_1to70.csv, made by
  tools/data/make_mooring_table.py); the force controller and the winch must actuate it
  while the heave itself moves the spring's top end.

  Gains: the retuned case 1 set of case1_steps.yaml (kp = 7 V/N, ki = kd = 0, observer
  omega_o = 60 rad/s); the rig's hand-tuned gains are in undefined rig units and were
  not converted.  Force ring: 0.02 N white noise, 1 mV ADC step.
start: 0.0
stop: 20.0
base_step: 0.001
algorithm: gauss-seidel
order: [wave, mooring, winch, vessel, ring, observer, ctrl]
components:
  wave:
    type: wave_sine
    parameters: {amplitude: 0.057, period: 1.55, bias: 0.5}
  mooring:
    type: lookup_mooring
  winch:
    type: motor_winch
    # 4.07 N at the start (the table's falling branch at zero heave):
    # T = k1 k_line / (k1 + k_line) (x0 + l_w - z - y0)
    parameters: {parameter_set: datasheet, l_start: 0.0815}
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
  - wave.heave_rate -> mooring.heave_rate
  - mooring.f_ref -> ctrl.f_ref
  - observer.f_hat -> ctrl.f_fb
  - ctrl.u -> winch.u
  - ctrl.u -> observer.u
safety:       # checked after every macro step; a violation: safe state (0 V), exit 5
  policy: abort
  limits:
    - {signal: vessel.T, max_line_tension: 12.0}    # N (peak in this run ~7.9 N)
    - {signal: vessel.T, min_pretension: 1.0}       # N: the line stays taut (min ~2.5 N)
    - {signal: winch.i, max_motor_current: 5.0}     # A (peak ~2.0 A)
    - {signal: winch.speed, max_motor_speed: 2000}  # rpm (peak ~1170 rpm)
    - {signal: ctrl.u, max_command_rate: 1000}      # V/s (noise-driven peak ~210 V/s)
record:
  variables: [mooring.f_ref, wave.heave, wave.heave_rate, vessel.T, ring.f_meas, observer.f_hat, wave.z, ctrl.u, winch.speed, winch.i]
expect:
  - {name: "tracking RMS", metric: rms_error, signal: vessel.T, reference: mooring.f_ref, window: [2, 20], max: 0.15}
  - {name: "tracking max", metric: max_error, signal: vessel.T, reference: mooring.f_ref, window: [2, 20], max: 0.3}
  - {name: "line never pushes", metric: min, signal: vessel.T, min: 0.0}
plot:
  title: "Case 1: lookup mooring, heave 0.057 m / 1.55 s"
  window: [0, 10]
  panels:
    - title: Line force
      ylabel: N
      signals: [mooring.f_ref, ring.f_meas, observer.f_hat, vessel.T]
      labels: {mooring.f_ref: "reference (lookup mooring)", ring.f_meas: "measured (force ring)",
               observer.f_hat: "estimated (observer)", vessel.T: "true line tension"}
    - title: Heave of the oscillator
      ylabel: m
      signals: [wave.heave]
      labels: {wave.heave: "heave (up positive)"}
    - title: Tracking error
      ylabel: N
      error: [vessel.T, mooring.f_ref]
      labels: {error: "true tension - reference"}
