"""bearing_diag: bearing diagnostics.

The ``diagnostic`` node; the signal processing in :mod:`bearing_diag.dsp` (no ROS imports).
"""
