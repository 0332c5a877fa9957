# drivers library: see the helper's work
