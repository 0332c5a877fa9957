grid: {alpha: [0, 350, 10], beta: [-90, 90, 15]}
mounting: {angles_deg: [0.5, -1, 90]}
bounds: {v_max: [0.01, 0.002, 0], u_max: {"12": 0.001}}
convention: A2
solver: {kind: ipopt, support_threshold: 1e-9, polish: true, clp_warm_start: false, ipopt_tolerance: 1e-10, ipopt_max_iterations: 300}
