# The health state the simulation is emulating, published on every change
# (latched: transient_local) so that tests and reports can measure detection
# latency from the switch.
#
# header.stamp = simulated time of the first sample that carries the new state.
# Lengths in m, angles in rad.

std_msgs/Header header

string CONDITION_HEALTHY="healthy"
string CONDITION_OUTER_RACE="outer_race"
string CONDITION_INNER_RACE="inner_race"
string CONDITION_BALL="ball"

string bearing               # catalog name, e.g. "ER16K"
string condition             # one of the CONDITION_* values
float64 defect_diameter_m    # spall extent along the rolling direction [m]
float64 defect_depth_m       # [m]
float64 defect_width_m       # across the raceway [m]
float64 defect_angle_rad     # angular position of an outer-race spall [rad]

# Index of the first sample (per stream, same order) that carries the new state.
string[] sensor_ids
uint64[] first_sample_indices
