"""analyze_dataset: the diagnostic node's pipeline over whole data sets, one table out.

Usage::

    ros2 run bearing_diag analyze_dataset DIR_OR_BAGS... [--labels labels.csv] [--scheduler
    ADDRESS]
                                          [--workers N] [-o table.csv] [--bearing NAME]
                                          [--catalog-file FILE] [--channels a,b] [--speed
                                          given|estimate]

(``rig-run bearing_diag analyze_dataset ...`` without a ROS install.) Inputs: bags, CWRU/MFPT
``.mat`` files, CSV/TSV/WAV recordings with a metadata YAML beside them (``<stem>.yaml``, keys
as for bag_convert), or folders holding any of these. Every input runs the node's pipeline
(:mod:`bearing_diag.batch`, the dsp library, no DDS) with the node's defaults; the table has
one row per input and bearing (each channel analysed with the bearing it sits on, e.g. CWRU's
drive-end and fan-end bearings): file, bearing, speed used (given / estimated), verdict and
windows with an alarm per fault type. With ``--labels`` (CSV ``file,truth``) a confusion matrix
follows. Local cores by default (one process each); ``--scheduler tcp://host:8786`` runs on a Dask
cluster. Exit code 0 when every input was analysed, 1 when some failed (listed at the end),
2 for bad arguments. See docs/diagnostics.md "Whole datasets".
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from bearing_common.catalog import FAULT_TYPES, CatalogError, load_bearing
from bearing_diag.batch import (
    DatasetError,
    Settings,
    confusion_matrix,
    find_inputs,
    format_confusion,
    read_labels,
    run_batch,
    table_rows,
    write_table,
)


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='analyze_dataset', description=__doc__.split('\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('inputs', nargs='+', type=Path, metavar='DIR_OR_BAGS',
                    help='bags, recordings (.mat, .csv/.tsv/.wav + .yaml) or folders of them')
    ap.add_argument('--labels', type=Path,
                    help='CSV with header "file,truth" (truth: healthy, outer_race, '
                    'inner_race, ball, cage): adds a truth column and a confusion matrix')
    ap.add_argument('--scheduler',
                    help='Dask distributed scheduler address (e.g. tcp://10.0.0.5:8786); '
                    'default: local processes')
    ap.add_argument('--scheduler-timeout', type=float, default=20.0, metavar='S',
                    help='seconds to try to reach the scheduler (default 20)')
    ap.add_argument('--workers', type=int, help='local worker processes (default: every core)')
    ap.add_argument('-o', '--output', type=Path, help='table CSV to write (default: print it)')
    ap.add_argument('--bearing', default='', help='catalog bearing for every input (default: each '
                    "recording's own label)")
    ap.add_argument('--catalog-file', default='',
                    help='user catalog YAML adding/overriding bearings '
                    '(default: $BEARING_CATALOG)')
    ap.add_argument('--channels', default='',
                    help='comma-separated channels to analyse (default: the '
                    "recording's fault channel, e.g. drive_end, else all)")
    ap.add_argument('--speed', choices=('given', 'estimate'), default='given',
                    help='given: the speed in the recording (shaft_state, tachometer, RPM); '
                    'estimate: ignore it and estimate the speed from the vibration, as the node '
                    'does without one')
    ap.add_argument('--shaft-speed-rpm', type=float, default=0.0,
                    help="constant speed for inputs without one (the node's shaft_speed_rpm)")
    ap.add_argument('--meta', default='', help='metadata YAML for a single CSV/WAV input')
    ap.add_argument('--no-progress', action='store_true', help='no progress bar')
    return ap


def main(args=None) -> int:
    ap = _parser()
    ns = ap.parse_args(sys.argv[1:] if args is None else args)
    if ns.workers is not None and ns.workers < 1:
        ap.error(f'--workers {ns.workers}: give 1 or more')
    if not (0.0 <= ns.shaft_speed_rpm < 1e5):
        ap.error(f'--shaft-speed-rpm {ns.shaft_speed_rpm}: give 0 (none) or a speed in rpm')
    if ns.bearing:
        try:
            from bearing_bag.recordings import converter_catalogs
            load_bearing(ns.bearing,
                         extra_catalog=converter_catalogs([ns.catalog_file] if ns.catalog_file
                                                                       else None))
        except CatalogError as exc:
            ap.error(f'--bearing: {exc}')
    truth = None
    if ns.labels is not None:
        try:
            truth = read_labels(ns.labels)
        except DatasetError as exc:
            ap.error(f'--labels: {exc}')
    inputs, problems = find_inputs(ns.inputs)
    if not inputs:
        ap.error('no input to analyse: ' + '; '.join(f'{p}: {m}' for p, m in problems))
    settings = Settings(bearing=ns.bearing, catalog_file=ns.catalog_file,
                        channels=tuple(c for c in ns.channels.split(',') if c), speed=ns.speed,
                        shaft_speed_rpm=ns.shaft_speed_rpm, meta=ns.meta)
    try:
        results = run_batch(inputs, settings, ns.workers, ns.scheduler,
                            progress=not ns.no_progress, scheduler_timeout_s=ns.scheduler_timeout)
    except OSError as exc:             # Dask: scheduler not reachable
                                       # (a TimeoutError is an OSError)
        print(f"analyze_dataset: error: cannot reach the Dask scheduler {ns.scheduler!r} "
              f"({exc}); start one with 'dask scheduler' and workers with 'dask worker ADDRESS', "
              "or drop --scheduler", file=sys.stderr)
        return 2
    if ns.output:
        write_table(results, ns.output, truth)
        print(f'analyze_dataset: wrote {ns.output} ({len(table_rows(results, truth))} rows)')
    else:
        write_table(results, sys.stdout, truth)
    ok = [r for r in results if not r.error]
    alarms = {
        k: sum(1 for r in ok if any(b.alarms.get(k) for b in r.bearings)) for k in FAULT_TYPES}
    print(f'analyze_dataset: {len(ok)} of {len(results)} inputs analysed; files with an alarm: '
          + ', '.join(f'{k} {v}' for k, v in alarms.items()))
    if truth is not None:
        classes, counts, unlabelled = confusion_matrix(results, truth)
        print(format_confusion(classes, counts))
        if unlabelled:
            print(f'analyze_dataset: {len(unlabelled)} analysed input(s) without a label in '
                  f'{ns.labels}: ' + ', '.join(Path(u).name for u in unlabelled))
    failed = [r for r in results if r.error]
    for p, m in problems:
        print(f'analyze_dataset: skipped {p}: {m}', file=sys.stderr)
    if failed:
        print(f'analyze_dataset: {len(failed)} input(s) failed:', file=sys.stderr)
        for r in failed:
            print(f'  {r.error}', file=sys.stderr)
    return 1 if failed or problems else 0


if __name__ == '__main__':
    sys.exit(main())
