# The Case Western Reserve University bearing test stand (CWRU Bearing Data Center,
# https://engineering.case.edu/bearingdatacenter, "Apparatus & Procedures"; Smith & Randall,
# MSSP 64-65, 2015, section 2): a 2 hp induction motor, a torque transducer/encoder and a
# dynamometer; the motor shaft carries the test bearings, no gearbox. Schema and the source of
# every number: docs/rig_file.md ("cwru_stand").
#
# ESTIMATES, to be replaced by the rig_calibrate fit from normal_0_97.mat: every number under
# `paths` (modes, gains, noise), the bearing mount and the radial load. The first estimates put
# the drive-end path's resonance near 3 kHz, where the real OR007@6 0 hp record has 77 % of its
# power in 2.5-3.5 kHz and 21 % in 3.5-4.5 kHz (under 1 % below 500 Hz: no gear mesh).
rig_file_version: 1
name: cwru_stand
description: "CWRU bearing test stand: 2 hp motor, direct drive, SKF 6205-2RS drive end (monitored), SKF 6203-2RS fan end, accelerometers at 12 o'clock on both end housings and on the base"
model_rate_hz: 48000.0          # [Hz] 4 x the 12 kHz DAQ rate; the 48 kHz drive-end option is rate 1:1
block_duration_s: 0.1           # [s]

drivetrain:
  stages: []                    # direct drive: the motor shaft carries both bearings
  shafts: [motor]
  monitored_shaft: motor
  reference_shaft_speed_rpm: 1797.0   # [rpm] 0 hp speed; amplitudes and noise below hold there
  shaft_1x_m_s2: [0.0]                # [m/s^2 peak] none here: the shaft lines are the paths'
  shaft_harmonics: 0                  # `orders`, fitted per position from normal_0_97.mat

bearings:
  - name: drive_end
    catalog: SKF_6205_2RS       # CWRU: "6205-2RS JEM SKF, deep groove ball bearing" (drive end)
    shaft: motor
    monitored: true
    mount:                      # the motor's drive-end bell as the model's bearing block:
      shaft_mass_kg: 2.0        # share of the 2 hp rotor (~4 kg) on this bearing (estimate)
      housing_mass_kg: 0.5      # (estimate)
      housing_stiffness_n_m: 9.64e+7  # from the stand's resonance: the fault records ring at
                                      # 3390-3450 Hz; shaft 2 kg - bearing (115 MN/m at 400 N with
                                      # the preload below; 79 MN/m at zero clearance) - housing
                                      # 0.5 kg - this spring keeps the block mode where 1.43e8 N/m
                                      # put it with the zero-clearance bearing
      housing_damping_ratio: 0.04     # the stand's resonance as its impacts ring it: half-power damping
                                      # 0.039-0.044 in the B007 and OR007@6 records (peak picking,
                                      # reports/match.md) and 0.036 from their envelope decay (0.58 ms
                                      # against the 0.42 ms of a twin at 0.05; docs/match.md)
      operating_clearance_m: -4.0e-6  # [m] radial, mounted and running (estimate; the stand's
                                      # fits are not published): Normal clearance 5-20 um
                                      # diametral (ISO 5753-1, bore 24-30 mm) less the SKF fit
                                      # reduction (k5 shaft: probable interference 4-19 um, times
                                      # f1 ~0.75 for d/D 0.48) and a warmer inner ring (~4 um):
                                      # -15..+3 um diametral, -7.5..+1.5 um radial. -4 um: the
                                      # shallowest preload that loads a 12 o'clock defect
                                      # (docs/rig_file.md, cwru_stand)
      defect_noise_force_n: 0.3       # [N rms] random force between the rings while damaged (debris,
                                      # roughened surface; docs/model.md, Defects). OR007@6_0_130 bounds
                                      # it: 0.16 N puts its SES line at 1x BPFO over the floor on the
                                      # real one's, 0.53 N its floor between impacts; 0.3 N is the most
                                      # (0.05 N steps) at which the twin of the 0.021 in outer-race
                                      # fault at 3 o'clock, 1 hp, still shows BPFO (docs/match.md)
  - name: fan_end
    catalog: SKF_6203_2RS       # CWRU: "6203-2RS JEM SKF" (fan end); simulated instead of the drive end
    shaft: motor                # for a fan-end fault (simulate_record --bearing fan_end)
    monitored: false
    mount:                      # the fan-end bell (estimate: the drive end's first one)
      shaft_mass_kg: 2.0
      housing_mass_kg: 0.5
      housing_stiffness_n_m: 1.8e+8
      housing_damping_ratio: 0.05

load:
  default: 0 hp
  load_zone_clock: 6            # CWRU: outer-race faults at 6 o'clock are "centred in the load zone"
  settings:                     # CWRU: motor load 0-3 hp; speeds as the records state them
    - {name: 0 hp, motor_speed_rpm: 1797.0, radial_load_n: 400.0}
    - {name: 1 hp, motor_speed_rpm: 1772.0, radial_load_n: 400.0}
    - {name: 2 hp, motor_speed_rpm: 1750.0, radial_load_n: 400.0}
    - {name: 3 hp, motor_speed_rpm: 1730.0, radial_load_n: 400.0}
  notes: >-
    The radial load is not published. 400 N (estimate) is the load with which the suite's
    model put the OR007@6 0 hp squared-envelope lines within 1 dB of the real record's; the
    motor torque (up to 12 N m at 3 hp, 1730 rpm) reaches the bearing through the coupling
    only by its misalignment, which is not known, so the load is held the same at every setting.

defect:                         # CWRU EDM faults: 0.007, 0.014, 0.021 in diameter, 0.011 in deep
  diameter_m: 1.778e-4          # 0.007 in
  depth_m: 2.794e-4             # 0.011 in
  width_m: 0.0                  # a round pit: width = diameter
  track_offset_m: 2.0e-3        # ball faults only: the pit's distance on the ball from its rolling track
                                # (not published; a ball's rolling axis is not fixed to it). 2 mm keeps
                                # pits of every CWRU size clear of the race contacts (a = 0.76 mm at
                                # 400 N, + half the pit <= 0.27 mm): the ball rolls past, and the bearing
                                # shows its defect noise only. Smith & Randall (2015) found no ball
                                # signature in most of the stand's ball records; B007_0_118's floor is the
                                # defect noise's within 2 dB (docs/match.md). 0 = a pit that strikes.

paths:
  - name: drive_end             # FITTED by rig_calibrate --noise-path to normal_0_97.mat (drive_end, 48 kHz,
    bearing: drive_end          # 1796 rpm) in 100-21000 Hz (what the 48 kHz record holds), rms log-PSD error
                                # 2.7 dB, with the drive end's operating clearance and support stiffness above;
                                # the noise's high-pass on a 1 Hz PSD in 20-500 Hz; OR007@6_1_131 (1773 rpm)
                                # the --speed-record (docs/match.md, The CWRU stand's drive-end path)
    modes: []                   # the bearing's vibration reaches the sensor on its housing as the mount gives
                                # it (the 3.4 kHz block mode is the mount's: bearings.drive_end.mount)
    noise_modes:                # the structure-borne noise's own path (it enters at the motor, the coupling,
                                # the base): fitted; the first one gives the floor its shape below 1 kHz
      - {frequency_hz: 639.7, damping_ratio: 0.2907, participation: 0.7078}
      - {frequency_hz: 3728.4, damping_ratio: 0.1402, participation: 0.2609}
      - {frequency_hz: 5321.3, damping_ratio: 0.0145, participation: 0.0098}
      - {frequency_hz: 19732.0, damping_ratio: 0.0059, participation: 0.0014}
    bearing_gains: {drive_end: 0.997, fan_end: 0.1}   # drive end fitted; the fan-end bearing's share an estimate
    drivetrain_gain: 1.0
    structural_noise_m_s2: 0.8719
    structural_noise_highpass_hz: 358.0   # under its shaft lines the record's floor falls ~23 dB from 500 to 100 Hz
    lines:                      # rig_calibrate's fixed narrow lines of normal_0_97.mat [m/s^2 rms]. 360 and
      # 1440 Hz (6 and 24 x the 60 Hz mains) stand 28-46 dB over the floor in every shared record (12 and
      # 48 kHz; at 1 hp 360 Hz stays and the strongest line near 1440 Hz is at 1441 Hz), so they are in
      # any stream. The 4.14 and 8.41 kHz groups (120 Hz apart: twice the 60 Hz mains) are 0.42 and
      # 0.15 m/s^2 in the 48 kHz record and 0.00-0.13 m/s^2 at 4.14 kHz in the 12 kHz fault records: the
      # 48 kHz acquisition's (docs/rig_file.md, cwru_stand)
      - {frequency_hz: 360.0, amplitude_m_s2: 0.1126}
      - {frequency_hz: 1440.0, amplitude_m_s2: 0.1088}
      - {frequency_hz: 4020.0, amplitude_m_s2: 0.0828, stream_rate_hz: 48000.0}
      - {frequency_hz: 4140.0, amplitude_m_s2: 0.4164, stream_rate_hz: 48000.0}
      - {frequency_hz: 4260.0, amplitude_m_s2: 0.293, stream_rate_hz: 48000.0}
      - {frequency_hz: 4380.0, amplitude_m_s2: 0.139, stream_rate_hz: 48000.0}
      - {frequency_hz: 6700.0, amplitude_m_s2: 0.0171, stream_rate_hz: 48000.0}
      - {frequency_hz: 8290.0, amplitude_m_s2: 0.025, stream_rate_hz: 48000.0}
      - {frequency_hz: 8410.0, amplitude_m_s2: 0.1506, stream_rate_hz: 48000.0}
      - {frequency_hz: 8530.0, amplitude_m_s2: 0.0086, stream_rate_hz: 48000.0}
      - {frequency_hz: 10350.0, amplitude_m_s2: 0.0046, stream_rate_hz: 48000.0}
      - {frequency_hz: 10470.0, amplitude_m_s2: 0.0038, stream_rate_hz: 48000.0}
    orders:                     # rig_calibrate's shaft-locked lines [m/s^2 rms at the housing, at 1797 rpm]:
      # the harmonics 1-10 x the shaft standing 10 dB over their floor (0.25 Hz PSD), and the two lines
      # that move with the speed from 0 to 1 hp, 161.75 -> 159.50 Hz (5.404 / 5.398 x the shaft) and
      # 973.25 -> 961.00 Hz (32.514 / 32.521 x), which the first fit had as fixed lines at 160 and 970 Hz.
      # Speed exponent 4 for the 1x (unbalance), 2 for the others (docs/rig_file.md, orders)
      - {order: 1.0, amplitude_m_s2: 0.00327, speed_exponent: 4.0}
      - {order: 2.0, amplitude_m_s2: 0.00205}
      - {order: 3.0, amplitude_m_s2: 0.00369}
      - {order: 4.0, amplitude_m_s2: 0.03019}
      - {order: 5.0, amplitude_m_s2: 0.01613}
      - {order: 5.404, amplitude_m_s2: 0.07721}
      - {order: 6.0, amplitude_m_s2: 0.00364}
      - {order: 7.0, amplitude_m_s2: 0.00638}
      - {order: 8.0, amplitude_m_s2: 0.02626}
      - {order: 9.0, amplitude_m_s2: 0.02389}
      - {order: 10.0, amplitude_m_s2: 0.02276}
      - {order: 32.514, amplitude_m_s2: 0.06427}
  - name: fan_end
    bearing: fan_end
    modes:
      - {frequency_hz: 2600.0, damping_ratio: 0.06, participation: 0.3}
    bearing_gains: {drive_end: 0.1, fan_end: 0.5}   # the other end's bearing through the motor frame
    drivetrain_gain: 1.0
    structural_noise_m_s2: 0.3
    structural_noise_highpass_hz: 147.0   # rig_calibrate --orders-only --noise-highpass, fan_end channel
    orders:                     # the same on normal_0_97.mat's fan_end channel, this path's modes, gains and
      # noise kept: harmonics 1-10 x the shaft [m/s^2 rms at the housing, at 1797 rpm]
      - {order: 1.0, amplitude_m_s2: 0.00287, speed_exponent: 4.0}
      - {order: 2.0, amplitude_m_s2: 0.00316}
      - {order: 3.0, amplitude_m_s2: 0.00262}
      - {order: 4.0, amplitude_m_s2: 0.02817}
      - {order: 5.0, amplitude_m_s2: 0.01003}
      - {order: 6.0, amplitude_m_s2: 0.01416}
      - {order: 7.0, amplitude_m_s2: 0.00541}
      - {order: 8.0, amplitude_m_s2: 0.01168}
      - {order: 9.0, amplitude_m_s2: 0.00594}
      - {order: 10.0, amplitude_m_s2: 0.00701}
  - name: base
    modes:
      - {frequency_hz: 1500.0, damping_ratio: 0.08, participation: 0.2}
    bearing_gains: {drive_end: 0.05, fan_end: 0.05}
    drivetrain_gain: 0.5
    structural_noise_m_s2: 0.2

streams:                        # bag_convert's layout of a CWRU .mat file: one stream, three channels
  - sensor_id: uniaxial
    sensor_model: IMI_608A11    # the stand's accelerometer model is not published; an industrial
    rate_hz: 12000.0            # ICP uniaxial (100 mV/g) stands in. 12 kHz; 48 kHz: --rate-hz 48000
    frame_id: housing
    channels:                   # at 12 o'clock, measuring vertically; labelled '+z' as bag_convert does
      - {name: drive_end, position: drive_end, axis: [0.0, 1.0, 0.0], axis_label: '+z'}
      - {name: fan_end, position: fan_end, axis: [0.0, 1.0, 0.0], axis_label: '+z'}
      - {name: base, position: base, axis: [0.0, 1.0, 0.0], axis_label: '+z'}
