# Seed test (Leturiondo et al. 2016, section 3): drive motor at constant 250 rpm, so the
# monitored (intermediate) shaft turns at 250 / 2.5 = 100 rpm; the test lasts 60 shaft turns.
description: "seed constant speed: motor 250 rpm = shaft 100 rpm, 60 shaft turns"
duration_s: 36.0
motor_rpm:
  - [0.0, 250.0]
