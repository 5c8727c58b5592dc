"""bag_convert: a real bearing recording (CWRU/MFPT .mat, CSV/WAV + YAML) -> a rosbag2 MCAP bag.

Usage::

    rig-run bearing_bag bag_convert RECORDING [--meta META.yaml] [--kind auto|cwru|mfpt|generic]
                                     [-o BAG_DIR] [--block-duration 0.1] [--start-time SECONDS]
                                     [--catalog-file USER_CATALOG.yaml]

The bag has the simulation's topics and types (/accel/<sensor>, /shaft_state,
/bearing_health); labels and provenance are in metadata.yaml custom_data and in the MCAP
metadata record ``bearing_rig``. See docs/bags.md.

Exit codes: 0 written, 2 bad argument (no such recording, an output that exists, a value
out of range), 1 a recording that cannot be converted (its content).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from bearing_bag import BagError
from bearing_bag.convert import DEFAULT_START_TIME_NS, recording_to_bag
from bearing_bag.recordings import bag_name, load_recording
from bearing_bag.writer import output_problem
from bearing_common.units import rad_s_to_rpm, seconds_to_ns


def main(args=None) -> int:
    parser = argparse.ArgumentParser(prog='bag_convert', description=__doc__.split('\n')[0])
    parser.add_argument('recording', type=Path)
    parser.add_argument('--meta', type=Path, help='metadata YAML of a CSV/WAV recording')
    parser.add_argument('--kind', default='auto', choices=('auto', 'cwru', 'mfpt', 'generic'))
    parser.add_argument('-o', '--output', type=Path, help='bag folder to create')
    parser.add_argument('--block-duration', type=float, default=0.1,
                        help='accelerometer block length [s] (0.001..10, default 0.1)')
    parser.add_argument('--start-time', type=float, default=None,
                        help='time of the first sample [s since the Unix epoch]; default: the '
                             "recording's date (MAT-file header, YAML start_time), else "
                             f'{DEFAULT_START_TIME_NS // 10**9} = 2000-01-01T00:00:00Z')
    parser.add_argument('--catalog-file', type=Path,
                        help='user bearing catalog (YAML) adding/overriding entries (default: '
                             '$BEARING_CATALOG)')
    ns = parser.parse_args(sys.argv[1:] if args is None else args)
    if not (math.isfinite(ns.block_duration) and 0.001 <= ns.block_duration <= 10.0):
        parser.error(f'--block-duration {ns.block_duration} s is out of range; use 0.001..10 s')
    if ns.start_time is not None and not (math.isfinite(ns.start_time) and ns.start_time > 0):
        parser.error(f'--start-time {ns.start_time} must be a finite number > 0 s (ROS reads '
                     'time 0 as "not set"); give seconds since the Unix epoch')
    if not ns.recording.is_file():
        parser.error(f'{ns.recording}: no such file')
    if ns.meta is not None and not ns.meta.is_file():
        parser.error(f'--meta {ns.meta}: no such file')
    out = ns.output or Path('bags') / bag_name(ns.recording, ns.kind)
    problem = output_problem(out)
    if problem:
        parser.error(problem if ns.output else f'{problem}; or give another with -o BAG_DIR')
    try:
        rec = load_recording(ns.recording, ns.meta, ns.kind,
                             extra_catalog=[ns.catalog_file] if ns.catalog_file else None)
        w = recording_to_bag(rec, out, ns.block_duration,
                             None if ns.start_time is None else seconds_to_ns(ns.start_time))
    except BagError as exc:
        print(f'bag_convert: error: {exc}', file=sys.stderr)
        return 1
    dur = max(s.duration_s for s in rec.streams)
    print(f'bag_convert: wrote {out} ({w.message_count} messages, {dur:.2f} s, '
          f'{w.bytes_written / 1e6:.2f} MB; bearing {rec.bearing}, {rec.condition}, '
          f'{rad_s_to_rpm(rec.shaft_speed_rad_s):.0f} rpm'
          + (', tachometer' if rec.tach_pulses_s is not None else
             ', speed channel' if rec.speed_profile is not None else '') + ')')
    if 'licence' in rec.provenance:
        print(f'bag_convert: licence of the source data: {rec.provenance["licence"]}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
