name: rx
encoding: lines
regex: 'X=([-+0-9.]+) Y=([-+0-9.]+) Z=([-+0-9.]+) N=([0-9]+)'
fields: {a1: 1, a2: {column: 2, scale: 2, offset: 1}, a3: 3, counter: 4}
counter_bits: 8
