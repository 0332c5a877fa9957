# daemon library: see the helper's work
