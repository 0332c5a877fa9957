# expect: expected a mapping
# key: (top level)
- grid
- sigma
