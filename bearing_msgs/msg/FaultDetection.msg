# The result of a search for one bearing fault frequency in one analysis window.
#
# header.stamp = time of the first sample of the analysed window.
# Frequencies in Hz, speed in rad/s, amplitudes of the squared envelope spectrum
# in (m/s^2)^2.

std_msgs/Header header

# Fault types: ball pass frequency outer race, ball pass frequency inner race,
# ball spin frequency, fundamental train (cage) frequency.
string FAULT_BPFO="BPFO"
string FAULT_BPFI="BPFI"
string FAULT_BSF="BSF"
string FAULT_FTF="FTF"

string fault_type            # one of the FAULT_* values
string bearing               # catalog name of the bearing, e.g. "ER16K"
string sensor_id
string channel_name

# True when the fault is detected in this window, and for how many consecutive
# windows the evidence has held (persistence).
bool detected
uint32 consecutive_windows

float64 shaft_speed_rad_s    # reference shaft speed used [rad/s]
float64 expected_hz          # kinematic fault frequency at that speed [Hz]
float64 measured_hz          # frequency of the line found [Hz]; 0 if none
float64 error_pct            # 100 * (measured - expected) / expected

uint32 harmonics_searched    # harmonics of the fault frequency looked at
uint32 harmonics_found       # harmonics that stood out of the local noise floor

float32 amplitude            # squared-envelope line amplitude [(m/s^2)^2]
float32 snr_db               # line over local noise floor [dB]
float32 confidence           # 0..1

# Envelope demodulation band used [Hz].
float64 band_low_hz
float64 band_high_hz

# Why the evidence holds or was withdrawn, in words: what it stands on (series or ball
# pattern, deviation from the kinematic frequency and the declarable range), or which
# rule took it away (a line outside the speed's uncertainty, a line another fault
# explains better). Empty when nothing was found.
string reason
