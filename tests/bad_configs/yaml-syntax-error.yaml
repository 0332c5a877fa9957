# expect: not valid YAML
# key: (syntax)
grid:
  alpha: [0, 360, 20
sigma: 2.0e-5
