? [a, b]
: &x {c: *x}
grid: {alpha: [1, 2], beta: !!str 3}
turntable: {registers: {alpha_target: {address: 70000}}, tcp: {host: 10.0.0.2, port: 502}}
"checks": ~
