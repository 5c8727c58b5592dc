# The seed's rig: SpectraQuest Gearbox Prognostics Simulator style two-stage spur gearbox, the
# monitored ER16K on the intermediate shaft, a PCB 356A17 triaxial and two IMI 608A11 uniaxials on
# its housing. The suite's default rig; its numbers are the simulation's parameter defaults
# (docs/rig.md, docs/model.md say where each comes from). Schema: docs/rig_file.md.
rig_file_version: 1
name: seed_gearbox
description: "Seed two-stage spur gearbox (32/80, 48/72), ER16K on the intermediate shaft, triaxial + 2 uniaxial accelerometers"
model_rate_hz: 51200.0          # [Hz] internal rate of the bearing model and the chain
block_duration_s: 0.1           # [s] one published block

drivetrain:
  stages: [[32, 80], [48, 72]]  # [driver, driven] teeth per stage, from the motor on
  shafts: [input, intermediate, output]
  monitored_shaft: intermediate
  reference_shaft_speed_rpm: 600.0   # [rpm] of the monitored shaft, where the amplitudes below hold
  shaft_1x_m_s2: [0.2, 0.3, 0.15]    # [m/s^2 peak] 1x line per shaft; harmonic h has 1/h
  shaft_harmonics: 3
  mesh_m_s2: [2.0, 1.2]              # [m/s^2 peak] first mesh harmonic per stage
  mesh_harmonics: 3
  mesh_modulation: 0.2

bearings:
  - name: intermediate
    catalog: ER16K
    shaft: intermediate
    monitored: true
    mount:                           # the bearing model's bearing block (ModelConfig defaults)
      shaft_mass_kg: 0.5
      housing_mass_kg: 0.5
      housing_stiffness_n_m: 2.0e+8
      housing_damping_ratio: 0.05

load:
  default: nominal
  load_zone_clock: 6                 # the radial load acts downwards
  settings:
    - name: nominal
      motor_speed_rpm: 1500.0        # [rpm] speed_profile's constant default (600 rpm at the shaft)
      radial_load_n: 500.0           # [N]

defect:                              # default spall of the simulation's defect parameters
  diameter_m: 2.0e-3
  depth_m: 2.0e-4
  width_m: 0.0                       # 0 = the diameter

paths:
  - name: housing
    bearing: intermediate
    modes:                           # gearbox casing modes (the bearing block's own mode is in the model)
      - {frequency_hz: 5600.0, damping_ratio: 0.03, participation: 0.25}
      - {frequency_hz: 9300.0, damping_ratio: 0.02, participation: 0.1}
    bearing_gains: {intermediate: 1.0}   # share of each bearing's outer-ring acceleration
    drivetrain_gain: 1.0
    structural_noise_m_s2: 0.3       # [m/s^2 rms] at the reference speed

streams:
  - sensor_id: triaxial
    sensor_model: PCB_356A17
    rate_hz: 25600.0
    frame_id: housing_triaxial
    channels:
      - {name: x, position: housing, axis: [1.0, 0.0, 0.0]}
      - {name: y, position: housing, axis: [0.0, 1.0, 0.0]}
      - {name: z, position: housing, axis: [0.0, 0.0, 1.0]}
  - sensor_id: uniaxial
    sensor_model: IMI_608A11
    rate_hz: 51200.0
    frame_id: housing
    channels:
      - {name: uniaxial_a, position: housing, axis: [0.0, 1.0, 0.0]}   # vertical
      - {name: uniaxial_b, position: housing, axis: [1.0, 0.0, 0.0]}   # horizontal
