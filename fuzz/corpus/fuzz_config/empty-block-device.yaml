block:
 serial: {device: "" }
  