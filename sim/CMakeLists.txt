# sim library: see the helper's work
