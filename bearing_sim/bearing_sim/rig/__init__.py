"""What the rig's housing sensors see besides the bearing, and the rig's speed profiles.

No ROS imports: the nodes ``speed_profile`` and ``simulation`` are thin shells around
these modules.

- :mod:`.profiles`: drive-motor speed profiles (constant, ramp, steps, YAML/CSV, seed presets)
- :mod:`.gearbox`: two-stage gearbox kinematics, shaft harmonics and gear-mesh vibration
- :mod:`.housing`: structural resonances of the housing (transmissibility)
- :mod:`.sensors`: accelerometer models (PCB 356A17, IMI 608A11)
- :mod:`.resample`: DAQ anti-alias filtering and decimation to each stream's rate
- :mod:`.speed_track`: the received shaft-speed knots the simulation is driven by
- :mod:`.chain`: the whole signal chain, block by block
"""
