# Seed test (Leturiondo et al. 2016, section 3): drive motor ramps linearly from 600 to
# 1000 rpm in 9.6 s, so the monitored shaft goes from 240 to 400 rpm; held afterwards.
description: "seed ramp: motor 600 -> 1000 rpm in 9.6 s = shaft 240 -> 400 rpm"
duration_s: 9.6
motor_rpm:
  - [0.0, 600.0]
  - [9.6, 1000.0]
