"""bearing_sim: the gearbox test-rig emulator.

The ``speed_profile`` and ``simulation`` nodes; the bearing model in :mod:`bearing_sim.model`
and the rig's signal chain in :mod:`bearing_sim.rig` (both without ROS imports).
"""
