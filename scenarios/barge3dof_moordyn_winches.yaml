name: barge3dof_moordyn_winches
description: >
  The 3-DOF barge (MODELS.md section 3, 1:70) moored by the mooring simulator in the loop,
  actuated by four motor-winches (MODELS.md section 8, issues 12 and 14).  Loop per 1 ms
  step: barge pose -> moordyn_mooring (scenarios/mooring/barge_4lines.txt: four FPSO
  lines in 2000 m water, computed at full scale, dofs: 3, Froude 1:70) -> resultant
  [fx, fz, my] about the centre of gravity -> line_allocation over the four basin lines
  (two bow, two stern, crossing to pulleys on the basin floor 3 m below, as
  barge3dof_winches.yaml) -> per line a force controller and a datasheet motor-winch
  (the case-1 rig's components) -> winch_line (50 N/m series stiffness, the case-1
  spring k1, so the case-1 gain kp = 7 V/N carries over) -> the true line tensions act
  on the barge at its attachment points.  The force ring (0.02 N noise, 1 mV ADC) is
  the controller's feedback.

  Per line, two feedforwards: lead_lag (T = 29.7 ms = 1 / (k_line r Kp_target 2 pi/60 /
  N kp), the force loop's own lag, band-limited at 3 ms) on the reference, and the
  attachment's line-length rate through -1 / 0.09631 V/(m/s) (the drum's line speed per
  volt) as u_ff, so the winch pays out what the barge's motion takes in.  Measured over
  2-20 s against the ideal-winch loop (tests/barge/test_barge_moordyn_winches.py):
  without the lead the P loop lags the 0.84 s reference (0.12-0.37 N RMS per line, barge
  motion within 2.4 % of its range); with it 0.014-0.044 N RMS and 0.7 %.  Mooring and
  allocation run at 1 kHz with the rest: at 100 Hz the lead differentiates their
  staircase, and the rectified error drifts the barge's almost unrestrained surge (2.5
  N/m from the lines) by 17 % of its range.

  Waves: regular, 2 m / 7 s full scale (0.837 s at 1:70).  MODELS.md gives no excitation
  forces, so they are an assumption: the Froude-Krylov forces of a 91 x 27 x 3 m box in
  deep water (undisturbed incident-wave pressure on the bottom and the end walls; no
  diffraction, no radiation; wave heading +x, elevation 2 cos(w t) at the CoG;
  cosim.models.barge.froude_krylov_box): X = 4.60 sin(w t) N, Z = -16.47 cos(w t) N,
  M = -13.04 sin(w t) N m at model scale (1.62 MN, 5.80 MN, 321 MN m full scale).  The
  barge is longer than the 76.5 m wave, so the pressure largely cancels along it.

  Expectations: the measured tracking (0.013 / 0.022 / 0.044 / 0.030 N RMS, 0.030 /
  0.044 / 0.082 / 0.057 N max over 2-20 s) with margin; the allocation reproduces the
  mooring resultant (residual ~1e-14) and is never infeasible; every line stays taut.
  tests/barge/test_barge_moordyn_winches.py compares the barge motion with the same
  loop with ideal winches (tension = reference).
start: 0.0
stop: 20.0
base_step: 0.001
algorithm: gauss-seidel
order: [wx, wz, wm, winch1, winch2, winch3, winch4, barge, line1, line2, line3, line4,
        ring1, ring2, ring3, ring4, mooring, alloc, lead1, lead2, lead3, lead4,
        ff1, ff2, ff3, ff4, ctrl1, ctrl2, ctrl3, ctrl4]
components:
  wx: {type: sine, parameters: {amplitude: 4.60, period: 0.8367}}
  wz: {type: sine, parameters: {amplitude: 16.47, period: 0.8367, phase: -1.5708}}
  wm: {type: sine, parameters: {amplitude: 13.04, period: 0.8367, phase: 3.1416}}
  barge:
    type: barge_3dof
    parameters: {scale: 70.0, z0: -0.0041,
                 a1_x: 0.6, a1_z: -0.04, w1_x: 4.0, w1_z: -3.0,
                 a2_x: -0.6, a2_z: -0.04, w2_x: -4.0, w2_z: -3.0,
                 a3_x: -0.6, a3_z: -0.04, w3_x: -1.0, w3_z: -3.0,
                 a4_x: 0.6, a4_z: -0.04, w4_x: 1.0, w4_z: -3.0}
  mooring:
    type: moordyn_mooring
    parameters: {file: mooring/barge_4lines.txt, dofs: 3, scale: 70.0, rho_ratio: 1.026}
  alloc:
    type: line_allocation
    parameters: {n_lines: 4, T_min: 1.0, T_max: 40.0,
                 w1_x: 4.0, w1_z: -3.0, w2_x: -4.0, w2_z: -3.0,
                 w3_x: -1.0, w3_z: -3.0, w4_x: 1.0, w4_z: -3.0}
  winch1: {type: motor_winch, parameters: {parameter_set: datasheet}}
  line1: {type: winch_line, parameters: {k_line: 50.0, T0: 4.68}}
  ring1: {type: force_ring, parameters: {noise_std: 0.02, quantization: 0.001, seed: 1}}
  lead1: {type: lead_lag, parameters: {T: 0.0297, T_f: 0.003}}
  ff1: {type: gain, parameters: {k: -10.383}}
  ctrl1: {type: force_controller, parameters: {kp: 7.0, ki: 0.0, kd: 0.0}}
  winch2: {type: motor_winch, parameters: {parameter_set: datasheet}}
  line2: {type: winch_line, parameters: {k_line: 50.0, T0: 4.68}}
  ring2: {type: force_ring, parameters: {noise_std: 0.02, quantization: 0.001, seed: 2}}
  lead2: {type: lead_lag, parameters: {T: 0.0297, T_f: 0.003}}
  ff2: {type: gain, parameters: {k: -10.383}}
  ctrl2: {type: force_controller, parameters: {kp: 7.0, ki: 0.0, kd: 0.0}}
  winch3: {type: motor_winch, parameters: {parameter_set: datasheet}}
  line3: {type: winch_line, parameters: {k_line: 50.0, T0: 7.069}}
  ring3: {type: force_ring, parameters: {noise_std: 0.02, quantization: 0.001, seed: 3}}
  lead3: {type: lead_lag, parameters: {T: 0.0297, T_f: 0.003}}
  ff3: {type: gain, parameters: {k: -10.383}}
  ctrl3: {type: force_controller, parameters: {kp: 7.0, ki: 0.0, kd: 0.0}}
  winch4: {type: motor_winch, parameters: {parameter_set: datasheet}}
  line4: {type: winch_line, parameters: {k_line: 50.0, T0: 7.069}}
  ring4: {type: force_ring, parameters: {noise_std: 0.02, quantization: 0.001, seed: 4}}
  lead4: {type: lead_lag, parameters: {T: 0.0297, T_f: 0.003}}
  ff4: {type: gain, parameters: {k: -10.383}}
  ctrl4: {type: force_controller, parameters: {kp: 7.0, ki: 0.0, kd: 0.0}}
connections:
  - wx.y -> barge.X
  - wz.y -> barge.Z
  - wm.y -> barge.M
  - barge.x -> mooring.surge
  - barge.z -> mooring.heave
  - barge.theta -> mooring.pitch
  - mooring.fx -> alloc.X_d
  - mooring.fz -> alloc.Z_d
  - mooring.my -> alloc.M_d
  - barge.x -> alloc.x
  - barge.z -> alloc.z
  - barge.p1_x -> alloc.p1_x
  - barge.p1_z -> alloc.p1_z
  - barge.p2_x -> alloc.p2_x
  - barge.p2_z -> alloc.p2_z
  - barge.p3_x -> alloc.p3_x
  - barge.p3_z -> alloc.p3_z
  - barge.p4_x -> alloc.p4_x
  - barge.p4_z -> alloc.p4_z
  - barge.l1 -> line1.l
  - barge.l1_rate -> line1.l_rate
  - winch1.l_w -> line1.l_w
  - winch1.v_w -> line1.v_w
  - line1.T -> winch1.T
  - line1.T -> barge.T1
  - line1.T -> ring1.f
  - ring1.f_meas -> ctrl1.f_fb
  - alloc.T1 -> lead1.u
  - lead1.y -> ctrl1.f_ref
  - ctrl1.u -> winch1.u
  - barge.l1_rate -> ff1.u
  - ff1.y -> ctrl1.u_ff
  - barge.l2 -> line2.l
  - barge.l2_rate -> line2.l_rate
  - winch2.l_w -> line2.l_w
  - winch2.v_w -> line2.v_w
  - line2.T -> winch2.T
  - line2.T -> barge.T2
  - line2.T -> ring2.f
  - ring2.f_meas -> ctrl2.f_fb
  - alloc.T2 -> lead2.u
  - lead2.y -> ctrl2.f_ref
  - ctrl2.u -> winch2.u
  - barge.l2_rate -> ff2.u
  - ff2.y -> ctrl2.u_ff
  - barge.l3 -> line3.l
  - barge.l3_rate -> line3.l_rate
  - winch3.l_w -> line3.l_w
  - winch3.v_w -> line3.v_w
  - line3.T -> winch3.T
  - line3.T -> barge.T3
  - line3.T -> ring3.f
  - ring3.f_meas -> ctrl3.f_fb
  - alloc.T3 -> lead3.u
  - lead3.y -> ctrl3.f_ref
  - ctrl3.u -> winch3.u
  - barge.l3_rate -> ff3.u
  - ff3.y -> ctrl3.u_ff
  - barge.l4 -> line4.l
  - barge.l4_rate -> line4.l_rate
  - winch4.l_w -> line4.l_w
  - winch4.v_w -> line4.v_w
  - line4.T -> winch4.T
  - line4.T -> barge.T4
  - line4.T -> ring4.f
  - ring4.f_meas -> ctrl4.f_fb
  - alloc.T4 -> lead4.u
  - lead4.y -> ctrl4.f_ref
  - ctrl4.u -> winch4.u
  - barge.l4_rate -> ff4.u
  - ff4.y -> ctrl4.u_ff
safety:       # checked after every macro step; a violation: safe state (0 V), exit 5
  policy: abort
  limits:
    - {signal: line1.T, max_line_tension: 40.0}
    - {signal: line2.T, max_line_tension: 40.0}
    - {signal: line3.T, max_line_tension: 40.0}
    - {signal: line4.T, max_line_tension: 40.0}
    - {signal: line1.T, min_pretension: 0.5}
    - {signal: line2.T, min_pretension: 0.5}
    - {signal: line3.T, min_pretension: 0.5}
    - {signal: line4.T, min_pretension: 0.5}
    - {signal: winch1.i, max_motor_current: 5.0}
    - {signal: winch2.i, max_motor_current: 5.0}
    - {signal: winch3.i, max_motor_current: 5.0}
    - {signal: winch4.i, max_motor_current: 5.0}
record:
  variables: [barge.x, barge.z, barge.theta, barge.F_X, barge.F_Z, barge.F_M, wx.y, wz.y, wm.y,
              mooring.fx, mooring.fz, mooring.my, mooring.T1, mooring.T2, mooring.T3, mooring.T4,
              alloc.X_a, alloc.Z_a, alloc.M_a, alloc.residual, alloc.infeasible_steps,
              alloc.T1, alloc.T2, alloc.T3, alloc.T4,
              line1.T, line2.T, line3.T, line4.T,
              ring1.f_meas, ring2.f_meas, ring3.f_meas, ring4.f_meas,
              ctrl1.u, ctrl2.u, ctrl3.u, ctrl4.u,
              winch1.i, winch2.i, winch3.i, winch4.i]
expect:
  - {name: "mooring resultant reproduced by the allocation", metric: max, signal: alloc.residual, max: 1.0e-6}
  - {name: "never infeasible", metric: max, signal: alloc.infeasible_steps, max: 0.0}
  - {name: "line 1 tracking RMS", metric: rms_error, signal: line1.T, reference: alloc.T1, window: [2, 20], max: 0.1}
  - {name: "line 1 tracking max", metric: max_error, signal: line1.T, reference: alloc.T1, window: [2, 20], max: 0.2}
  - {name: "line 1 taut", metric: min, signal: line1.T, min: 1.0}
  - {name: "line 2 tracking RMS", metric: rms_error, signal: line2.T, reference: alloc.T2, window: [2, 20], max: 0.1}
  - {name: "line 2 tracking max", metric: max_error, signal: line2.T, reference: alloc.T2, window: [2, 20], max: 0.2}
  - {name: "line 2 taut", metric: min, signal: line2.T, min: 1.0}
  - {name: "line 3 tracking RMS", metric: rms_error, signal: line3.T, reference: alloc.T3, window: [2, 20], max: 0.1}
  - {name: "line 3 tracking max", metric: max_error, signal: line3.T, reference: alloc.T3, window: [2, 20], max: 0.2}
  - {name: "line 3 taut", metric: min, signal: line3.T, min: 1.0}
  - {name: "line 4 tracking RMS", metric: rms_error, signal: line4.T, reference: alloc.T4, window: [2, 20], max: 0.1}
  - {name: "line 4 tracking max", metric: max_error, signal: line4.T, reference: alloc.T4, window: [2, 20], max: 0.2}
  - {name: "line 4 taut", metric: min, signal: line4.T, min: 1.0}
plot:
  title: "3-DOF barge at 1:70 on four MoorDyn lines, four motor-winches"
  window: [0, 10]
  panels:
    - {title: Motion, ylabel: "m, rad", signals: [barge.x, barge.z, barge.theta]}
    - {title: "Mooring resultant (MoorDyn, 3-DOF interface)", ylabel: "N, N m", signals: [mooring.fx, mooring.fz, mooring.my]}
    - title: "Line tensions: reference (allocation) and true (winch lines)"
      ylabel: N
      signals: [alloc.T1, alloc.T2, alloc.T3, alloc.T4, line1.T, line2.T, line3.T, line4.T]
    - {title: Tracking error line 3, ylabel: N, error: [line3.T, alloc.T3]}
