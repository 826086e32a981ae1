# The case 1 rig as an emulated device: the motor-winch pulls the line, the line's
# other end is the spring on the heaving oscillator (heave_vessel, m = 0), the force
# ring measures the tension.  cosim sends the drive voltage u and the oscillator
# position z_osc; the device answers with the measured force and the winch state.
# Run it alone with `cosim device devices/case1_rig.yaml --run case1_hil`.
device: rig
rate: 500            # Hz
watchdog: 0.5        # s without a command -> u = 0 V (loose: CI shares 2 cores; a rig PC: 0.02)
safe: {u: 0.0, z_osc: 0.5}   # 0 V; the oscillator back at its mean position
limits:
  u: {min: -10.0, max: 10.0}
driver: emulated
options:
  step: 0.001
  components:
    winch:
      type: motor_winch
      parameters: {parameter_set: datasheet, l_start: 0.0815}
    vessel:
      type: heave_vessel
      parameters: {m: 0.0, k1: 50.0, x0: 0.8, y0: 0.3}
    ring:
      type: force_ring
      parameters: {noise_std: 0.02, quantization: 0.001, seed: 1}
  connections:
    - winch.l_w -> vessel.l_w
    - winch.v_w -> vessel.v_w
    - vessel.T -> winch.T
    - vessel.T -> ring.f
  inputs: {u: winch.u, z_osc: vessel.z_osc}
  outputs: {f_meas: ring.f_meas, T: vessel.T, l_w: winch.l_w, speed: winch.speed, i: winch.i}
  latency: 0.0
  jitter: 0.0
  drop: 0.0
