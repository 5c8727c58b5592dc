# The CWRU stand's fault matrix (docs/datasets.md): the conditions, sizes, clock positions and
# loads of the CWRU Bearing Data Center's 12 kHz drive-end records, simulated. `make sim2real`
# trains its classifier on this set only. The multibody model, the one `make match` holds
# against the real records: its envelope lines at the fault orders stand 4x higher over the
# floor than the reduced model's do on the same cases (pre-whitened SES depth at BPFO 0.24
# against 0.06; the real records 0.72), and trained on it the order-grid features alone get
# 0.778 of the real windows against 0.489 (docs/datasets.md). Every case's path is randomised
# (`randomise`) within what
# the rig file cannot know, so a classifier trained on the set cannot rely on it.
dataset_version: 1
name: cwru_stand
description: "CWRU stand, drive end: healthy, inner race, outer race @3/6/12, ball; 0.007/0.014/0.021 in; 0-3 hp; ball on and off its rolling track; 3 seeds; 4 s at 12 kHz (228 cases)"
rig: cwru_stand
conditions: [healthy, inner_race, outer_race, ball]
defect_sizes_in: [0.007, 0.014, 0.021]   # CWRU EDM fault diameters; depth: the rig file's 0.011 in
defect_clocks: [3, 6, 12]                # outer race only (6 = centre of the load zone)
defect_track_offsets_m: [0.0, 2.0e-3]    # ball only: a pit on the rolling track, and one clear of
                                         # it (the rig file's; most of the stand's ball records show
                                         # no ball signature: docs/match.md)
loads: [0 hp, 1 hp, 2 hp, 3 hp]
seeds: 3                                 # records per case, each with its own seed
seed_base: 0
duration_s: 4.0                          # four 1 s windows per record
settle_s: 0.5
model_mode: multibody
rate_hz: 12000.0
randomise:                               # per case, drawn from its seed (docs/datasets.md)
  noise_floor_db: [0.0, 20.0]            # structural noise re the rig file's, which is fitted to
                                         # the healthy record normal_0_97: a bearing in service
                                         # is never quieter than the healthy one; up to 10x
  path_gain_db: [-6.0, 6.0]              # bearing-to-sensor gain: the path numbers are estimates
  resonance_jitter: 0.1                  # housing modes +-10 %: mounting, temperature
