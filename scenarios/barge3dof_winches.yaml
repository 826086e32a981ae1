name: barge3dof_winches
description: >
  The study's next step (MODELS.md sections 3 and 8): the 3-DOF barge (surge, heave,
  pitch; section-3 panel-code matrices, Froude-scaled entry by entry to 1:70) held by
  four lines in the vertical plane, two from the bow and two from the stern, each pair
  crossing fore and aft to winches on the basin floor 3 m below (earth points
  x = +-1 m and +-4 m).  The mooring is a linear-spring stand-in for the mooring
  simulator (barge3dof_moordyn_winches.yaml has MoorDyn lines and motor-winches): desired resultant
  X_d = -6.5 x [N] (surge period ~12 s model, ~100 s full), Z_d = -5 z - 40 [N]
  (40 N net pretension down), M_d = -2 theta [N m].  line_allocation turns it into
  four tensions within 10..60 N (lines 1 and 2 reach the 10 N minimum in the wave troughs); the winches are ideal (tension = reference).
  Regular waves, 2 m / 7 s full scale = 0.0286 m / 0.837 s at 1:70; MODELS.md gives no
  excitation forces, so they are an assumption: the Froude-Krylov estimate of a 91 x 27
  x 3 m box (cosim.models.barge.froude_krylov_box, as barge3dof_moordyn_winches.yaml):
  X = 4.60 sin(w t) N, Z = -16.47 cos(w t) N, M = -13.04 sin(w t) N m at model scale.  100 Hz: cosim analyze frequency barge_3dof --scale 70
  recommends 35 Hz.
start: 0.0
stop: 20.0
base_step: 0.01
algorithm: gauss-seidel
order: [wx, wz, wm, barge, kx, kz, km, alloc]
components:
  wx: {type: sine, parameters: {amplitude: 4.60, period: 0.8367}}
  wz: {type: sine, parameters: {amplitude: 16.47, period: 0.8367, phase: -1.5708}}
  wm: {type: sine, parameters: {amplitude: 13.04, period: 0.8367, phase: 3.1416}}
  barge:
    type: barge_3dof
    parameters: {scale: 70.0, z0: -0.008,
                 a1_x: 0.6, a1_z: -0.04, w1_x: 4.0, w1_z: -3.0,
                 a2_x: -0.6, a2_z: -0.04, w2_x: -4.0, w2_z: -3.0,
                 a3_x: -0.6, a3_z: -0.04, w3_x: -1.0, w3_z: -3.0,
                 a4_x: 0.6, a4_z: -0.04, w4_x: 1.0, w4_z: -3.0}
  kx: {type: gain, parameters: {k: -6.5}}
  kz: {type: gain, parameters: {k: -5.0, offset: -40.0}}
  km: {type: gain, parameters: {k: -2.0}}
  alloc:
    type: line_allocation
    parameters: {n_lines: 4, T_min: 10.0, T_max: 60.0,
                 w1_x: 4.0, w1_z: -3.0, w2_x: -4.0, w2_z: -3.0,
                 w3_x: -1.0, w3_z: -3.0, w4_x: 1.0, w4_z: -3.0}
connections:
  - wx.y -> barge.X
  - wz.y -> barge.Z
  - wm.y -> barge.M
  - barge.x -> kx.u
  - barge.z -> kz.u
  - barge.theta -> km.u
  - kx.y -> alloc.X_d
  - kz.y -> alloc.Z_d
  - km.y -> alloc.M_d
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
  - alloc.T1 -> barge.T1
  - alloc.T2 -> barge.T2
  - alloc.T3 -> barge.T3
  - alloc.T4 -> barge.T4
record:
  variables: [barge.x, barge.z, barge.theta, kx.y, kz.y, km.y, alloc.X_a, alloc.Z_a,
              alloc.M_a, alloc.residual, alloc.infeasible_steps,
              alloc.T1, alloc.T2, alloc.T3, alloc.T4]
expect:
  - {name: "resultant reproduced", metric: max, signal: alloc.residual, max: 1.0e-6}
  - {name: "surge force tracked", metric: rms_error, signal: alloc.X_a, reference: kx.y, max: 1.0e-6}
  - {name: "heave force tracked", metric: rms_error, signal: alloc.Z_a, reference: kz.y, max: 1.0e-6}
  - {name: "moment tracked", metric: rms_error, signal: alloc.M_a, reference: km.y, max: 1.0e-6}
  - {name: "never infeasible", metric: max, signal: alloc.infeasible_steps, max: 0.0}
  - {name: "line 1 taut", metric: min, signal: alloc.T1, min: 9.999999}
  - {name: "line 2 taut", metric: min, signal: alloc.T2, min: 9.999999}
  - {name: "line 3 taut", metric: min, signal: alloc.T3, min: 9.999999}
  - {name: "line 4 taut", metric: min, signal: alloc.T4, min: 9.999999}
  - {name: "line 1 below max", metric: max, signal: alloc.T1, max: 60.000001}
  - {name: "heave bounded", metric: max, signal: barge.z, max: 0.05}
plot:
  title: "3-DOF barge at 1:70, four lines, allocation of a linear mooring stand-in"
  panels:
    - {title: Motion, ylabel: "m, rad", signals: [barge.x, barge.z, barge.theta]}
    - {title: Resultant, ylabel: "N, N m", signals: [kx.y, alloc.X_a, kz.y, alloc.Z_a, km.y, alloc.M_a]}
    - {title: Line tensions, ylabel: N, signals: [alloc.T1, alloc.T2, alloc.T3, alloc.T4]}
