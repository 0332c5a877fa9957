# The seed paper's setup (config/paper-2022.yaml) with one joint plan for all
# 18 targets: every target at its own optimum (tolerance 0),
# every admissible group used at every chosen position, positions ordered for
# the stand's move time. `standcal plan --config config/paper-2022-joint.yaml
# --out out/paper-2022-joint` (about 15–30 s on 2 cores).
grid:
  alpha: [0, 360, 1]
  beta: [0, 360, 1]
mounting:
  Q: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
bounds:
  v_max: [0.01356, 0, 0]
  u_max: {"12": 0.00408, "13": 0.01764, "23": 0.01764}
convention: A1
sigma: 1.0e-6
plan:
  joint: true
  search: thorough       # proves 27 the fewest on the whole grid (~30 s); a run's default is quick
  tolerance: 0.0          # 0.05: every target within 5 % of its optimum, fewer positions
  restarts: 100
  speed_deg_s: [20, 30]
  accel_deg_s2: [40, 60]
  settle_s: 2
  dwell_s: 10
