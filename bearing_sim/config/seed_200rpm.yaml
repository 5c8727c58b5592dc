# Seed test (Leturiondo et al. 2016, section 3): drive motor at constant 500 rpm, so the
# monitored (intermediate) shaft turns at 500 / 2.5 = 200 rpm; the test lasts 60 shaft turns.
description: "seed constant speed: motor 500 rpm = shaft 200 rpm, 60 shaft turns"
duration_s: 18.0
motor_rpm:
  - [0.0, 500.0]
