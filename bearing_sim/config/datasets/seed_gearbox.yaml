# The seed gearbox's fault matrix (docs/datasets.md): the monitored bearing healthy and with
# each fault at the seed's four shaft speeds (100/200/400/600 rpm at the output shaft = 250,
# 500, 1000, 1500 rpm at the motor through the 2.5:1 stage), on the multibody model.
dataset_version: 1
name: seed_gearbox
description: "seed gearbox: healthy, inner race, outer race @6, ball; 0.5 and 1 mm; 100-600 rpm shaft; 2 seeds; 5 s (56 cases)"
rig: seed_gearbox
conditions: [healthy, inner_race, outer_race, ball]
defect_sizes_m: [0.0005, 0.001]
defect_clocks: [6]
loads: [nominal]
motor_speeds_rpm: [250, 500, 1000, 1500]
seeds: 2
duration_s: 5.0
settle_s: 0.5
model_mode: multibody
