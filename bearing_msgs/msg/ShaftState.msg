# State of one shaft of the rig, published by the speed-profile node.
#
# Units: rad, rad/s, rad/s^2 (SI, REP-103).
# header.stamp = the time at which this state holds.

std_msgs/Header header

# Which shaft this is, e.g. "intermediate" (the monitored bearing's shaft).
string shaft_id

# Angular speed of the shaft [rad/s] (positive = nominal direction).
float64 speed_rad_s

# Angular acceleration of the shaft [rad/s^2].
float64 acceleration_rad_s2

# Unwrapped shaft angle since the profile started [rad] (encoder angle).
# Computed order tracking can resample to constant angle from this.
float64 angle_rad

# Speed of the drive motor [rad/s] and the ratio speed_rad_s / motor_speed_rad_s.
float64 motor_speed_rad_s
float64 ratio_to_motor
