# The four constant-speed tests of the seed one after the other (motor 250, 500, 1000,
# 1500 rpm = shaft 100, 200, 400, 600 rpm), each held for its 60 shaft turns after a
# 1 s linear speed change, then the 600 -> 1000 rpm ramp of 9.6 s.
description: "seed tests in sequence: shaft 100, 200, 400, 600 rpm (60 turns each), then the ramp"
duration_s: 86.6
motor_rpm:
  - [0.0, 250.0]
  - [36.0, 250.0]
  - [37.0, 500.0]
  - [55.0, 500.0]
  - [56.0, 1000.0]
  - [65.0, 1000.0]
  - [66.0, 1500.0]
  - [72.0, 1500.0]
  - [73.0, 600.0]
  - [77.0, 600.0]
  - [86.6, 1000.0]
