name: case1_delay
description: >
  Case 1 (case1_lookup.yaml: rig, gains, lookup mooring, 0.057 m / 1.55 s heave) with a
  loop delay of 20 ms between the measured motion and the mooring simulator (two
  samples of the study's 100 Hz loop): heave and heave rate reach the lookup mooring
  through pure_delay blocks.  ``truth`` is the same mooring on the undelayed motion,
  the force the line should get; the tracking error is measured against it.  No
  compensation: see case1_delay_compensated.yaml.
start: 0.0
stop: 20.0
base_step: 0.001
algorithm: gauss-seidel
order: [wave, link_h, link_v, mooring, truth, winch, vessel, ring, observer, ctrl]
components:
  wave:
    type: wave_sine
    parameters: {amplitude: 0.057, period: 1.55, bias: 0.5}
  link_h:
    type: pure_delay          # the loop delay: the mooring simulator gets the motion late
    parameters: {delay: 0.02}
  link_v:
    type: pure_delay
    parameters: {delay: 0.02}
  mooring:
    type: lookup_mooring      # the mooring simulator, fed the delayed motion
  truth:
    type: lookup_mooring      # the same line on the undelayed motion: the force it should get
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
  - wave.heave -> link_h.u
  - wave.heave_rate -> link_v.u
  - wave.z -> vessel.z_osc
  - wave.z -> observer.z_meas
  - winch.l_w -> vessel.l_w
  - winch.v_w -> vessel.v_w
  - vessel.T -> winch.T
  - vessel.T -> ring.f
  - ring.f_meas -> observer.f_meas
  - link_h.y -> mooring.heave
  - link_v.y -> mooring.heave_rate
  - wave.heave -> truth.heave
  - wave.heave_rate -> truth.heave_rate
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
  variables: [truth.f_ref, mooring.f_ref, wave.heave, link_h.y, vessel.T, ring.f_meas, observer.f_hat, ctrl.u]
expect:
  # undelayed (case1_lookup.yaml) over 4-20 s: 0.106 N; here measured 0.184 N
  - {name: "tracking RMS against the undelayed force", metric: rms_error, signal: vessel.T, reference: truth.f_ref, window: [4, 20], min: 0.17, max: 0.20}
  - {name: "line never pushes", metric: min, signal: vessel.T, min: 0.0}
