#!/usr/bin/env python3
"""`make bench`: run every bench/bench_*.py and merge the results.

Each module exposes ``run() -> dict`` (flat keys such as "sim_multibody_rtf"). The
merged dict goes to reports/bench.json, with the machine and the time of the run,
and a table to reports/bench.md (the one place the README and docs quote figures from).
A module that fails is reported with its error and makes the run exit non-zero; the
others still run.

Repeated runs: ``--repeat N`` runs each selected module N times; every numeric key then
holds the median in bench.json, and ``_runs[key]`` its ``min``/``median``/``max``, the
number of runs ``n`` and the date of the runs, which bench.md shows as a range. A key's
entry changes only when its module ran, so a partial run keeps the other keys' dates.
``--only KEY,KEY`` merges only those keys of the modules' results (e.g. the stream speed
without the 10-minute soak's result of the same module, run shorter for the occasion).

Usage: python tools/bench.py [--repeat N] [--only KEYS] [NAME ...]
(NAME = bench module without bench_, e.g. model)
"""
import argparse
import importlib.util
import json
import os
import platform
import statistics
import sys
import time
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REPORTS = ROOT / 'reports'


def _machine() -> dict:
    import numpy
    return {'python': platform.python_version(), 'numpy': numpy.__version__,
            'cpu_count': os.cpu_count(), 'machine': platform.machine(),
            'processor': platform.processor() or platform.machine()}


def _numeric(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def summarize(values: list, date_utc: str) -> dict:
    """min / median / max of repeated runs of one numeric key (rounded like the values)."""
    return {'min': min(values), 'median': round(statistics.median(values), 3), 'max': max(values),
            'n': len(values), 'date_utc': date_utc}


def _table(results: dict) -> list:
    meta = results['_meta']
    lines = ['# Benchmarks', '',
             f"Machine: {meta['machine']}. Each key is from the latest run of its module (date per key); "
             'numbers from repeated runs (`tools/bench.py --repeat N`) are the median and the range '
             'min - max over the n runs.', '',
             '| key | value (median) | range over runs | runs | date (UTC) |', '|---|---|---|---|---|']
    runs = results.get('_runs', {})
    for k in sorted(k for k in results if not k.startswith('_')):
        v, r = results[k], runs.get(k, {})
        shown = json.dumps(v) if isinstance(v, (dict, list)) else v
        rng = f"{r['min']} - {r['max']}" if r.get('n', 1) > 1 and 'min' in r else ''
        lines.append(f"| `{k}` | {shown} | {rng} | {r.get('n', 1)} | {r.get('date_utc', '')} |")
    return lines


def main(argv=None, bench_dir: Path = ROOT / 'bench', reports: Path = REPORTS) -> int:
    parser = argparse.ArgumentParser(prog='bench.py', description='run the benchmark modules')
    parser.add_argument('names', nargs='*', help='modules without bench_ (default: all)')
    parser.add_argument('--repeat', type=int, default=1, help='runs of each module (default 1)')
    parser.add_argument('--only', default='', help='comma-separated keys to merge (default: all)')
    ns = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if ns.repeat < 1:
        parser.error('--repeat must be >= 1')
    only = {k for k in ns.only.split(',') if k}
    mods = sorted(Path(bench_dir).glob('bench_*.py'))
    if ns.names:
        mods = [m for m in mods if m.stem[len('bench_'):] in ns.names]
    reports = Path(reports)
    reports.mkdir(exist_ok=True)
    out_path = reports / 'bench.json'
    results = json.loads(out_path.read_text()) if out_path.exists() and (ns.names or only) else {}
    meta = results.setdefault('_meta', {})
    runs = results.setdefault('_runs', {})
    for k in results:                 # keys of older runs: dated by the run that wrote them
        if not k.startswith('_') and k not in runs:
            runs[k] = {'n': 1, 'date_utc': meta.get('date_utc', '')}
    now = time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())
    meta.update({'machine': _machine(), 'date_utc': now})
    failed = []
    for path in mods:
        name = path.stem
        got: dict = {}
        t0 = time.monotonic()
        try:
            for i in range(ns.repeat):
                print(f'[bench] {name} (run {i + 1} of {ns.repeat}) ...', flush=True)
                spec = importlib.util.spec_from_file_location(name, path)
                mod = importlib.util.module_from_spec(spec)
                spec.loader.exec_module(mod)
                res = {k: v for k, v in mod.run().items() if not only or k in only}
                for k, v in res.items():
                    got.setdefault(k, []).append(v)
                    print(f'[bench]   {k} = {v}')
            for k, vals in got.items():
                if all(_numeric(v) for v in vals):
                    runs[k] = summarize(vals, now)
                    results[k] = runs[k]['median']
                else:                 # text or structured: the last run, with its count
                    runs[k] = {'n': len(vals), 'date_utc': now}
                    results[k] = vals[-1]
            meta.setdefault('durations_s', {})[name] = round((time.monotonic() - t0) / ns.repeat, 1)
        except Exception as exc:  # report and keep going: one broken bench must not hide the rest
            traceback.print_exc()
            failed.append(name)
            meta.setdefault('errors', {})[name] = f'{type(exc).__name__}: {exc}'
        out_path.write_text(json.dumps(results, indent=2, sort_keys=True) + '\n')
    (reports / 'bench.md').write_text('\n'.join(_table(results)) + '\n')
    print(f'[bench] wrote {out_path} and {reports / "bench.md"}')
    if failed:
        print(f'[bench] FAILED: {", ".join(failed)}', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
