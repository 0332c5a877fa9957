# expect: a readable plan.yaml (from `standcal plan`); cannot open
# key: run.plan_file
grid:
  alpha: [0, 360, 20]
  beta: [0, 360, 20]
sigma: 2.0e-5
run:
  g_model: 9.81
  plan_file: no-such-plan.yaml
hardware:
  backend: simulated
