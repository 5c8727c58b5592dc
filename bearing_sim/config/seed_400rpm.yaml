# Seed test (Leturiondo et al. 2016, section 3): drive motor at constant 1000 rpm, so the
# monitored (intermediate) shaft turns at 1000 / 2.5 = 400 rpm; the test lasts 60 shaft turns.
description: "seed constant speed: motor 1000 rpm = shaft 400 rpm, 60 shaft turns"
duration_s: 9.0
motor_rpm:
  - [0.0, 1000.0]
