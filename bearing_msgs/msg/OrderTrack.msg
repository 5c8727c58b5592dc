# One sample of order tracks: the amplitude of named orders of the reference
# shaft at one time. A stream of these messages is the order track (amplitude
# of each order versus time or versus speed).
#
# header.stamp = time of the first sample of the analysed window.

std_msgs/Header header

string sensor_id
string channel_name

# Mean speed of the reference shaft during the window [rad/s].
float64 shaft_speed_rad_s

# Parallel arrays, one entry per tracked order:
string[] order_names      # e.g. "1x", "2x", "BPFO", "2xBPFO"
float64[] orders          # order [cycles per revolution]
float32[] amplitudes      # amplitude [m/s^2, peak]; envelope orders in (m/s^2)^2
