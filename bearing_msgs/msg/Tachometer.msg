# Tachometer pulses of one shaft, as a once-per-revolution (or N-per-rev) sensor
# would give them. Published by the speed-profile node (or a converter).
#
# Units: s. header.stamp = reference time t_ref of this message; each pulse is at
# t_ref + pulse_offsets_s[k]. Offsets are >= 0 and increasing.

std_msgs/Header header

# Which shaft the sensor watches, e.g. "intermediate".
string shaft_id

# Pulses per shaft revolution (1 for a once-per-rev key-phasor).
uint32 pulses_per_revolution

# Running index of the first pulse in this message (pulse 0 = the first pulse
# of the stream; pulse k happens when the shaft angle crosses
# 2*pi*k/pulses_per_revolution). Lets a subscriber detect lost messages.
uint64 first_pulse_index

# Pulse times relative to header.stamp [s]. May be empty.
float64[] pulse_offsets_s
