rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 10100000000
  starting_time:
    nanoseconds_since_epoch: 949327183000000000
  message_count: 205
  topics_with_message_count:
  - topic_metadata:
      name: /bearing_health
      type: bearing_msgs/msg/BearingHealth
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_12a960a7c9301a49265321cd60f257ac87a1d059b2066e3e39cf7eac5b9ba23d
    message_count: 1
  - topic_metadata:
      name: /shaft_state
      type: bearing_msgs/msg/ShaftState
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_3e3c1e405eaeda371542296cf6f87e67d87482fe2bc30fe9012449f4f057784f
    message_count: 102
  - topic_metadata:
      name: /accel/uniaxial
      type: bearing_msgs/msg/AccelerometerBlock
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_8dfa9d3036b3dfb0f470e7e1dad11370fe5c11098d0a1ea140daa0b43be3c381
    message_count: 102
  compression_format: ''
  compression_mode: ''
  relative_file_paths:
  - cwru_OR007_6_0_0.mcap
  files:
  - path: cwru_OR007_6_0_0.mcap
    starting_time:
      nanoseconds_since_epoch: 949327183000000000
    duration:
      nanoseconds: 10100000000
    message_count: 205
  custom_data:
    bearing: SKF_6205_2RS
    condition: outer_race
    fault_label: OR007@6
    defect_diameter_m: '0.00017779999999999998'
    load: 0 hp
    shaft_speed_rad_s: '188.07668019490893'
    shaft_speed_rpm: '1796.0'
    shaft_id: motor
    speed_source: constant
    sample_rate_hz.uniaxial: '12000.0'
    channels.uniaxial: drive_end,fan_end,base
    provenance.dataset: CWRU Bearing Data Center
    provenance.source_file: 12k_Drive_End_OR007@6_0_130.mat
    provenance.source_sha256: 35a095307d0971477049b343a1b5981dde465a58fb7f233ad89b035068c1717d
    provenance.fault_label: OR007@6
    provenance.url: https://engineering.case.edu/bearingdatacenter
    provenance.units_in_source: g
    provenance.conversion: m/s^2 = g * 9.80665
    provenance.sensor_position: 'housing at 12 o''clock (base: on the base plate)'
    provenance.fault_channel: drive_end
    provenance.end: Drive_End
    provenance.note: drive_end sits on the SKF 6205-2RS, fan_end on the SKF 6203-2RS;
      the fault is in the drive-end bearing
    provenance.start_time: '2000-01-31T13:59:43+00:00'
    provenance.start_time_source: 'MAT-file header "Created on" (local time of the
      writing PC, no zone given: read as UTC)'
    block_duration_s: '0.1'
  ros_distro: jazzy
