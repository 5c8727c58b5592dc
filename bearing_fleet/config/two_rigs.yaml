# Two rigs on one machine (docs/fleet.md): rig1 healthy, rig2 with a 2 mm outer-race spall,
# both at the seed's 600 rpm in real time with the reduced model, each with its diagnostic
# node; rig2 also records its streams into bags/rig2_<date>-<time>/.
#   make fleet FLEET=bearing_fleet/config/two_rigs.yaml     (or: rig-run bearing_fleet fleet two_rigs)
status_period_s: 5.0
on_failure: keep_running
defaults:
  preset: seed_600rpm
  bearing: ER16K
  model_mode: reduced
rigs:
  - namespace: rig1
    condition: healthy
  - namespace: rig2
    condition: outer_race
    recorder: true
