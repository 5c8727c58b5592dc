# Parameters of the rig's two nodes with their defaults (the seed_gearbox rig's), except preset (node
# default: none) (load with
#   rig-run bearing_sim speed_profile --ros-args --params-file <this file>
#   rig-run bearing_sim simulation --ros-args --params-file <this file>
# ; the /** wildcard makes it apply in any namespace). Units SI unless the name says rpm.
# Every parameter is described by `ros2 param describe` (descriptions and ranges).
# Installed to share/bearing_sim/config/rig.yaml.

# The rig's gearbox, one value for both nodes (speed_profile maps motor -> shaft with z2/z1; the
# simulation puts shaft and mesh lines on it and refuses a shaft_state whose ratio disagrees).
/**:
  ros__parameters:
    rig: seed_gearbox              # the rig file (share/bearing_sim/rigs/, docs/rig_file.md); the values
                                   # below are the seed rig's, and every one given here overrides the rig
                                   # file: with another rig, give only the parameters you change
    load: ''                       # the rig's load setting; '' = its default
    gear_teeth: [32, 80, 48, 72]   # z1 input pinion, z2 intermediate gear, z3, z4; motor/shaft = 80/32

/**/speed_profile:
  ros__parameters:
    profile: constant            # constant | ramp | steps | file
    preset: seed_600rpm          # a bundled profile, overrides `profile`: seed_100rpm, seed_200rpm,
                                 # seed_400rpm, seed_600rpm, seed_ramp, seed_all_speeds
    motor_speed_rpm: 1500.0      # constant
    ramp_start_rpm: 600.0        # ramp
    ramp_end_rpm: 1000.0
    ramp_duration_s: 9.6
    ramp_delay_s: 0.0
    steps_rpm: [250.0, 500.0, 1000.0, 1500.0]   # steps
    step_duration_s: 10.0
    step_transition_s: 1.0
    profile_file: ""             # file: YAML (motor_rpm: [[t_s, rpm], ...]) or CSV (time_s,motor_rpm)
    publish_rate_hz: 50.0        # shaft_state (12 states per shaft turn at 600 rpm; docs/fleet.md)
    tachometer_rate_hz: 20.0
    pulses_per_revolution: 1
    shaft_id: intermediate
    wait_for_subscribers: 1      # profile time 0 once shaft_state has this many subscribers (0 = at once)

/**/simulation:
  ros__parameters:
    bearing: ER16K
    catalog_file: ''             # user catalog YAML (adds or overrides entries); empty = $BEARING_CATALOG
    condition: healthy           # healthy | outer_race | inner_race | ball   (run-time switchable)
    defect_diameter_m: 0.002     # run-time switchable
    defect_depth_m: 0.0002       # run-time switchable
    defect_width_m: 0.0          # 0 = diameter; run-time switchable
    defect_angle_rad: -1.5707963267948966   # load zone; run-time switchable
    defect_track_offset_m: 0.0   # ball spall's distance from the rolling track [m]; run-time switchable
    radial_load_n: 500.0
    cage_slip: 0.01
    model_mode: multibody        # multibody (the seed's model) | reduced (imposed cage slip)
    integrator: fast             # multibody: fast | reference (docs/model.md, Fast integrator)
    model_rate_hz: 51200.0
    triaxial_rate_hz: 25600.0
    uniaxial_rate_hz: 51200.0
    block_duration_s: 0.1
    fast_clock: false
    duration_s: 0.0
    start_after_subscribers: 0
    shaft_state_timeout_s: 0.5
    seed: 0
    shaft_1x_m_s2: [0.2, 0.3, 0.15]
    shaft_harmonics: 3
    mesh_m_s2: [2.0, 1.2]
    mesh_harmonics: 3
    mesh_modulation: 0.2
    reference_shaft_speed_rpm: 600.0
    housing_modes_hz: [5600.0, 9300.0]
    housing_damping_ratios: [0.03, 0.02]
    housing_participation: [0.25, 0.1]
    structural_noise_m_s2: 0.3
    sensor_noise: true
    triaxial_sensor_model: PCB_356A17
    uniaxial_sensor_model: IMI_608A11
    triaxial_sensitivity_error: 0.0
    uniaxial_sensitivity_error: 0.0
    uniaxial_angles_rad: [1.5707963267948966, 0.0]
