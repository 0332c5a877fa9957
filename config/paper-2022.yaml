# The seed paper's setup (Izvestiya RAN, Theory and Control Systems, 2022, No. 2):
# mounting Q = I, convention A1 (Γ lower-triangular), the 1° grid on [0°, 360°]².
# The paper's own sign bounds are illegible in the extracted text; these values
# reproduce its Tables 1–2 (see docs/estimator.md).
grid:
  alpha: [0, 360, 1]
  beta: [0, 360, 1]
mounting:
  Q: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
bounds:
  v_max: [0.01356, 0, 0]        # |κ|, |Δα − α*|, |ε| bounds, rad
  u_max: {"12": 0.00408, "13": 0.01764, "23": 0.01764}   # off-diagonal |U⁰| bounds, rad
convention: A1
sigma: 1.0e-6                   # |ρ| after averaging, fractions of g (1 µg)
plan: {joint: false}            # the paper's plans: every target on its own optimal positions
