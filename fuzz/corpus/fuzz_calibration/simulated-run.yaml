# standcal calibration of accelerometer block SIM-0001 (run 20261216T074232Z-5075, stand standsim (simulated))
#
# To apply it: for raw readings r = (r1, r2, r3) of this block in m/s2
# (raw counts: r = counts * readings.counts_scale), the specific force in the
# block's own frame is
#
#     f = C[s] * (r - b)
#
# with b = compensation.b and s = the signs of (r - b), one character per axis,
# '+' for >= 0 and '-' for < 0 (e.g. "+-+"): C["+++"] is C+, C["---"] is C-,
# the other six mix the axes' signs. f is in m/s2, scaled so that gravity
# reads g_model.value (see not_determined); its frame is described by `frame`.
#
# C[s] = (I + G_s)^-1: G_s has the scale factors U_pp of block.scale_factors on
# its diagonal (U_pp_plus or U_pp_minus by the sign of axis p) and the
# misalignments Gamma_pj of block.misalignment off it
# (A1: lower triangle, Gamma_12 = Gamma_13 = Gamma_23 = 0). The block's model is r = (I + G_s) f + b,
# with b = g_model.value * (w1, w2, w3).
# Every estimate has its guaranteed (worst-case) error; with them |f - f_true|
# is bounded per axis as docs/calibration.md section 3 derives (standcal apply
# prints it). stand_and_mounting is recorded here but is not part of the block.
# Schema: docs/calibration.md.
schema: standcal-calibration/1
block_serial: SIM-0001
stand: standsim (simulated)
run_id: 20261216T074232Z-5075
run_started_utc: 2026-12-16T07:42:32.211Z
run_finished_utc: 2026-12-16T07:42:40.211Z
written_utc: 2026-12-16T09:18:37.620Z
software_version: 0.1.0
config_hash: be6ada3ff5003bf3ecd7ac29a2941124ffb2311c526dde97561098363a38e1cc
convention: A1
frame: "A1: axis 1 along accelerometer 1's sensitive axis, axis 2 in the plane of accelerometers 1 and 2, axis 3 completing a right-handed frame (misalignment matrix lower-triangular)"
sigma: 2.0000000000000002e-05
g_model:
  value: 9.8100000000000005
  unit: m/s2
  source: run.g_model of the run's configuration
readings:
  unit: m/s2
  counts_scale: 9.9999999999999995e-07
block:
  scale_factors:
    U11_plus: {unit: "1", estimate: 0.0017865115570143231, guaranteed_error: 4.1243650490231048e-05}
    U11_minus: {unit: "1", estimate: 0.0016676362283654955, guaranteed_error: 4.1243650742662973e-05}
    U22_plus: {unit: "1", estimate: -0.00023088228621100232, guaranteed_error: 4.1243649132811534e-05}
    U22_minus: {unit: "1", estimate: -0.0001310019353174975, guaranteed_error: 4.1243648405622473e-05}
    U33_plus: {unit: "1", estimate: 0.0011700140030089343, guaranteed_error: 4.8405535915407946e-05}
    U33_minus: {unit: "1", estimate: 0.0013189041653641803, guaranteed_error: 4.8405535156376395e-05}
  misalignment:
    Gamma21: {unit: "1", estimate: 0.00090725403205039665, guaranteed_error: 4.0617067670519532e-05}
    Gamma31: {unit: "1", estimate: -0.0010975503323273851, guaranteed_error: 4.061706484602349e-05}
    Gamma32: {unit: "1", estimate: 0.00069355978863292215, guaranteed_error: 4.0617067751502096e-05}
  bias:
    w1: {unit: "g", estimate: 0.0012192476105395396, guaranteed_error: 2.1243648670972086e-05}
    w2: {unit: "g", estimate: -0.00081469535565086861, guaranteed_error: 2.1243649132811512e-05}
    w3: {unit: "g", estimate: 0.001527337367959852, guaranteed_error: 2.8405533398941752e-05}
  misalignment_matrix:
    estimate:
      - [0, 0, 0]
      - [0.00090725403205039665, 0, 0]
      - [-0.0010975503323273851, 0.00069355978863292215, 0]
    guaranteed_error:
      - [0, 0, 0]
      - [4.0617067670519532e-05, 0, 0]
      - [4.061706484602349e-05, 4.0617067751502096e-05, 0]
stand_and_mounting:
  kappa: {unit: "rad", estimate: 0.00030248667623701694, guaranteed_error: 2.0308532488576418e-05}
  dalpha_minus_alpha_star: {unit: "rad", estimate: 0.00060023878686481257, guaranteed_error: 2.0308533372770947e-05}
  epsilon: {unit: "rad", estimate: 0.00049915619589785442, guaranteed_error: 2.0621824463322667e-05}
  theta3: {unit: "rad", estimate: 0.0013010896836840944, guaranteed_error: 2.0308533985225865e-05}
  theta2: {unit: "rad", estimate: -0.001203819183537709, guaranteed_error: 2.0308533080008805e-05}
  theta1: {unit: "rad", estimate: 0.00079876741466987301, guaranteed_error: 2.0308532903606411e-05}
compensation:
  b: [0.011960819059392884, -0.0079921614389350214, 0.014983179579686149]
  b_guaranteed_error: [0.00020840019346223616, 0.00020840019799288093, 0.00027865828264361862]
  C:
    "+++":
      - [0.99821667437482497, 0, 0]
      - [-0.00090584524630791879, 1.0002309356051515, 0]
      - [0.0010949402051598951, -0.00069290924276556895, 0.99883135332995965]
    "-++":
      - [0.9983351401522319, 0, 0]
      - [-0.0009059527496827561, 1.0002309356051515, 0]
      - [0.0010950701498361848, -0.00069290924276556895, 0.99883135332995965]
    "+-+":
      - [0.99821667437482497, 0, 0]
      - [-0.00090575475831275985, 1.0001310190990731, 0]
      - [0.0010949401424744033, -0.00069284002567969189, 0.99883135332995965]
    "++-":
      - [0.99821667437482497, 0, 0]
      - [-0.00090584524630791879, 1.0002309356051515, 0]
      - [0.0010947773940672078, -0.00069280621128456539, 0.99868283305161043]
    "--+":
      - [0.9983351401522319, 0, 0]
      - [-0.00090586225094871559, 1.0001310190990731, 0]
      - [0.0010950700871432534, -0.00069284002567969189, 0.99883135332995965]
    "-+-":
      - [0.9983351401522319, 0, 0]
      - [-0.0009059527496827561, 1.0002309356051515, 0]
      - [0.0010949073194214973, -0.00069280621128456539, 0.99868283305161043]
    "+--":
      - [0.99821667437482497, 0, 0]
      - [-0.00090575475831275985, 1.0001310190990731, 0]
      - [0.0010947773313910369, -0.00069273700449085714, 0.99868283305161043]
    "---":
      - [0.9983351401522319, 0, 0]
      - [-0.00090586225094871559, 1.0001310190990731, 0]
      - [0.0010949072567378881, -0.00069273700449085714, 0.99868283305161043]
not_determined:
  - "the split of scale factor and gravity error: 1 + U_pp = (g/ĝ)(1 + Γ_pp) with the unknown local g, so the compensated specific force reads ĝ (g_model) for gravity, whatever g is; use a known g to rescale"
  - "the block frame's orientation relative to anything outside the block: the frame is defined by the block's own axes (A1: axis 1 along accelerometer 1's sensitive axis, axis 2 in the plane of accelerometers 1 and 2, axis 3 completing a right-handed frame (misalignment matrix lower-triangular))"
  - "the split between the stand's inner-angle error Δβ and the mounting angles: only θ = ϑ − Δβ·Q e₃ is determined, so theta1..3 describe the mounting up to Δβ"
  - "the split of the outer-angle error Δα and the inner-axis tilt α*: only Δα − α*"
  - "anything outside the model r = (I + Γ±) f + b: temperature dependence (the run holds one temperature), drift after the run, nonlinearity beyond the sign-dependent scale factors, dynamic errors"
