# A block of consecutive samples from one multi-channel accelerometer stream.
#
# Units: acceleration in m/s^2 (SI, REP-103), time in s, rates in Hz.
# header.stamp    = time of the FIRST sample of this block (sample k is at
#                   stamp + k / sample_rate_hz).
# header.frame_id = the sensor's frame (e.g. "housing_triaxial"); channel axes
#                   are given in this frame.

std_msgs/Header header

# Identifier of the physical sensor or stream, e.g. "triaxial" or "uniaxial".
string sensor_id

# Sample rate of every channel in this block [Hz].
float64 sample_rate_hz

# Index of the first sample of this block in the stream, counted from 0 at the
# stream's first sample. Consecutive blocks satisfy
#   next.first_sample_index == this.first_sample_index + this.num_samples
# so gaps, repeats and reordering are detectable.
uint64 first_sample_index

# Number of samples per channel in this block.
uint32 num_samples

# One entry per channel, in the order used by `data`:
# a name (e.g. "x", "uniaxial_a") and the measuring axis in header.frame_id,
# written as a signed axis "+x", "-y", "+z" (or a unit vector "0.6,0.8,0").
string[] channel_names
string[] channel_axes

# Samples [m/s^2], channel-major (planar) layout:
#   data[c * num_samples + i] = channel c, sample i
# len(data) == len(channel_names) * num_samples.
float32[] data
