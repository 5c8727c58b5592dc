# A spectrum of one channel, on a frequency axis [Hz] or an order axis
# [orders = cycles per shaft revolution].
#
# header.stamp = time of the first sample of the analysed window.
# Bin k is at axis_start + k * axis_resolution (in Hz or in orders).

std_msgs/Header header

uint8 KIND_AMPLITUDE = 0   # single-sided amplitude spectrum, values in m/s^2 (peak)
uint8 KIND_PSD = 1         # power spectral density, values in (m/s^2)^2/Hz
uint8 KIND_ENVELOPE = 2    # squared envelope spectrum, values in (m/s^2)^2
uint8 KIND_ORDER = 3       # order amplitude spectrum, values in m/s^2 (peak)

uint8 AXIS_FREQUENCY = 0   # axis in Hz
uint8 AXIS_ORDER = 1       # axis in orders of the reference shaft

uint8 kind
uint8 axis

# Where the data came from: sensor_id of the block stream and channel name.
string sensor_id
string channel_name

float64 axis_start        # first bin [Hz or orders]
float64 axis_resolution   # bin spacing [Hz or orders]
float32[] values          # one value per bin, unit as given by `kind`

string window             # e.g. "hann"
float64 window_duration_s # length of one analysed segment [s] (orders: of the data)
uint32 averages           # number of averaged segments (Welch), 1 if none
float64 overlap           # segment overlap fraction, 0..1

# Demodulation band of an envelope spectrum [Hz]; 0, 0 when not applicable.
float64 band_low_hz
float64 band_high_hz

# Mean speed of the reference shaft during the window [rad/s]; 0 if unknown.
float64 shaft_speed_rad_s
