name: case1_hil
description: >
  Case 1 with hardware in the loop: the motor-winch, the line with the spring on the
  oscillator and the force ring are a device behind a proxy (here the emulated rig of
  devices/case1_rig.yaml, started by cosim on this host; for the real rig point
  endpoint: at its bridge instead, docs/hil_recipe.md).  The wave, the lookup mooring,
  the force observer and the controller stay in cosim and run on the wall clock at
  500 Hz (what this 2-core CI machine holds under load; the bridge runs at 500 Hz too).
  Gains as case1_lookup (kp = 7 V/N, observer omega_o = 60 rad/s).  The rig sees the
  drive command one macro step late (Gauss-Seidel order, plus the bus), so the
  tolerances are case 1's (RMS 0.15 N, max 0.3 N) on the true tension.
start: 0.0
stop: 6.0
base_step: 0.002
real_time: true
algorithm: gauss-seidel
order: [wave, mooring, observer, ctrl, rig]
components:
  wave:
    type: wave_sine
    parameters: {amplitude: 0.057, period: 1.55, bias: 0.5}
  mooring:
    type: lookup_mooring
  rig:
    proxy:
      device: rig
      bridge: ../devices/case1_rig.yaml
      stale_after: 0.5     # loose for a shared CI machine (200 ms stalls seen); a rig: 0.02
      sample: hold
      safe: {u: 0.0, z_osc: 0.5}
      on_fault: abort
  observer:
    type: force_observer
    parameters: {parameter_set: datasheet, m: 0.0, k1: 50.0, x0: 0.8, y0: 0.3, omega_o: 60.0}
  ctrl:
    type: force_controller
    parameters: {kp: 7.0, ki: 0.0, kd: 0.0}
connections:
  - wave.z -> rig.z_osc
  - wave.z -> observer.z_meas
  - rig.f_meas -> observer.f_meas
  - wave.heave -> mooring.heave
  - wave.heave_rate -> mooring.heave_rate
  - mooring.f_ref -> ctrl.f_ref
  - observer.f_hat -> ctrl.f_fb
  - ctrl.u -> rig.u
  - ctrl.u -> observer.u
record:
  variables: [mooring.f_ref, wave.heave, rig.T, rig.f_meas, observer.f_hat, ctrl.u, rig.speed,
              rig.i, rig.sample_age, rig.sample_gaps, rig.sample_duplicates, rig.late_commands,
              rig.device_flags, rig.command_gap, rig.loop_delay]
expect:
  - {name: "tracking RMS", metric: rms_error, signal: rig.T, reference: mooring.f_ref, window: [2, 6], max: 0.15}
  - {name: "tracking max", metric: max_error, signal: rig.T, reference: mooring.f_ref, window: [2, 6], max: 0.3}
  - {name: "line never pushes", metric: min, signal: rig.T, min: 0.0}
  - {name: "samples fresh", metric: max, signal: rig.sample_age, max: 0.05}
plot:
  title: "Case 1, hardware in the loop (emulated rig, 500 Hz)"
  panels:
    - title: Line force
      ylabel: N
      signals: [mooring.f_ref, rig.f_meas, observer.f_hat, rig.T]
    - title: Sample age
      ylabel: s
      signals: [rig.sample_age]
    - title: Tracking error
      ylabel: N
      error: [rig.T, mooring.f_ref]
