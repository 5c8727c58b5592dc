# Seed test (Leturiondo et al. 2016, section 3): drive motor at constant 1500 rpm, so the
# monitored (intermediate) shaft turns at 1500 / 2.5 = 600 rpm; the test lasts 60 shaft turns.
description: "seed constant speed: motor 1500 rpm = shaft 600 rpm, 60 shaft turns"
duration_s: 6.0
motor_rpm:
  - [0.0, 1500.0]
