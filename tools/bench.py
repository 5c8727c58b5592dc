#!/usr/bin/env python3
"""`make bench`: run every bench/bench_*.py and merge the results.

Each module exposes ``run() -> dict`` (flat keys such as "sim_multibody_rtf"). The
merged dict goes to reports/bench.json, with the machine, its yardstick and the time of
the run, and a table to reports/bench.md (the one place the README and docs quote
figures from); then the README's "Measured" table is regenerated from the reports
(tools/measured_table.py).

Failures: a module that raises, or a key whose value could not be measured (``None``,
NaN, or a string starting with ``failed``), makes the run exit non-zero and is named on
stderr; the other modules still run.

Freshness: every key records the date of the run that measured it and the module that
wrote it (``_runs[key]``). A key that this run did not refresh (a partial run: module
names or ``--only``; or a module that failed) keeps its old value and date and is marked
``stale`` in bench.json and bench.md; a key that its module, run successfully, no longer
returns is dropped. So after a full run that exits 0 no key is stale.

Yardstick: ``_meta.yardstick`` holds the CPU model, the core count and the reference
integrator's speed (``sim_multibody_reference_rtf``, measured by bench_model) with its
date, so a figure can be read against the machine that produced it.

Repeated runs: ``--repeat N`` runs each selected module N times; every numeric key then
holds the median in bench.json, and ``_runs[key]`` its ``min``/``median``/``max`` and the
number of runs ``n``, which bench.md shows as a range. ``--only KEY,KEY`` merges only
those keys of the modules' results.

Usage: python tools/bench.py [--repeat N] [--only KEYS] [--reports DIR] [NAME ...]
(NAME = bench module without bench_, e.g. model)
"""
import argparse
import importlib.util
import json
import math
import os
import platform
import statistics
import sys
import time
import traceback
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REPORTS = ROOT / 'reports'
YARDSTICK_KEY = 'sim_multibody_reference_rtf'


def cpu_model(cpuinfo: Path = Path('/proc/cpuinfo')) -> str:
    """The CPU's model name (``model name`` in /proc/cpuinfo), or platform's guess."""
    try:
        for line in cpuinfo.read_text().splitlines():
            if line.lower().startswith('model name'):
                return line.split(':', 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _machine() -> dict:
    import numpy
    return {'python': platform.python_version(), 'numpy': numpy.__version__,
            'cpu_model': cpu_model(), 'cpu_count': os.cpu_count(), 'machine': platform.machine()}


def _numeric(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def unmeasured(v) -> bool:
    """True for a value that says it could not be measured."""
    return v is None or (isinstance(v, float) and math.isnan(v)) or \
        (isinstance(v, str) and v.lower().startswith('failed'))


def summarize(values: list, date_utc: str) -> dict:
    """min / median / max of repeated runs of one numeric key (rounded like the values)."""
    return {'min': min(values), 'median': round(statistics.median(values), 3), 'max': max(values),
            'n': len(values), 'date_utc': date_utc}


def _table(results: dict) -> list:
    meta = results['_meta']
    m, y = meta['machine'], meta.get('yardstick', {})
    yard = (f"reference integrator {y['value']}x real time "
            f"({y['date_utc']}{', stale' if y.get('stale') else ''})"
            if y.get('value') is not None else 'reference integrator not measured')
    lines = ['# Benchmarks', '',
             f"Machine: {m.get('cpu_model', '?')}, {m.get('cpu_count', '?')} cores; yardstick: "
             f"{yard}. Run {meta['date_utc']} ({'partial' if meta.get('partial') else 'full'}). "
             "Each key is from the latest run of its module (date per key); *stale* = not "
             "refreshed by the latest run. Numbers from repeated runs (`tools/bench.py --repeat "
             "N`) are the median and the range min - max over the n runs.",
             '', '| key | value (median) | range over runs | runs | date (UTC) |',
             '|---|---|---|---|---|']
    runs = results.get('_runs', {})
    for k in sorted(k for k in results if not k.startswith('_')):
        v, r = results[k], runs.get(k, {})
        shown = json.dumps(v) if isinstance(v, (dict, list)) else v
        rng = f"{r['min']} - {r['max']}" if r.get('n', 1) > 1 and 'min' in r else ''
        date = r.get('date_utc', '') + (' **stale**' if r.get('stale') else '')
        lines.append(f"| `{k}` | {shown} | {rng} | {r.get('n', 1)} | {date} |")
    durations = meta.get('durations_s', {})
    if durations:
        lines += ['', 'Module durations of the latest run [s]: ' +
                  ', '.join(f'{k} {v}' for k, v in sorted(durations.items()))]
    return lines


def _yardstick(results: dict, machine: dict) -> dict:
    r = results.get('_runs', {}).get(YARDSTICK_KEY, {})
    return {'cpu_model': machine['cpu_model'], 'cpu_count': machine['cpu_count'],
            'key': YARDSTICK_KEY, 'value': results.get(YARDSTICK_KEY),
            'date_utc': r.get('date_utc'),
            'stale': bool(r.get('stale', YARDSTICK_KEY not in results))}


def main(argv=None, bench_dir: Path = ROOT / 'bench', reports: Path = REPORTS) -> int:
    parser = argparse.ArgumentParser(prog='bench.py', description='run the benchmark modules')
    parser.add_argument('names', nargs='*', help='modules without bench_ (default: all)')
    parser.add_argument('--repeat', type=int, default=1, help='runs of each module (default 1)')
    parser.add_argument('--only', default='', help='comma-separated keys to merge (default: all)')
    parser.add_argument('--reports', type=Path, default=None,
                        help='write bench.json/bench.md there instead of reports/ (e.g. a trial '
                             'run with short settings; the README is then left alone)')
    ns = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if ns.reports is not None:
        reports = ns.reports
    if ns.repeat < 1:
        parser.error('--repeat must be >= 1')
    only = {k for k in ns.only.split(',') if k}
    mods = sorted(Path(bench_dir).glob('bench_*.py'))
    known = {m.stem[len('bench_'):] for m in mods}
    if set(ns.names) - known:
        parser.error(f"no bench module {', '.join(sorted(set(ns.names) - known))} "
                     f"(modules: {', '.join(sorted(known))})")
    if ns.names:
        mods = [m for m in mods if m.stem[len('bench_'):] in ns.names]
    partial = bool(ns.names or only)
    reports = Path(reports)
    reports.mkdir(exist_ok=True)
    out_path = reports / 'bench.json'
    results = json.loads(out_path.read_text()) if out_path.exists() else {}
    old_meta = results.pop('_meta', {})
    runs = results.setdefault('_runs', {})
    for k in results:                 # keys of older runs: dated by the run that wrote them
        if not k.startswith('_') and k not in runs:
            runs[k] = {'n': 1, 'date_utc': old_meta.get('date_utc', '')}
    now = time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())
    machine = _machine()
    meta = {'machine': machine, 'date_utc': now, 'partial': partial,
            'modules_run': [m.stem for m in mods], 'durations_s': {}, 'errors': {}}
    results['_meta'] = meta
    refreshed, ok_modules = set(), set()
    t_all = time.monotonic()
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
                    print(f'[bench]   {k} = {v}', flush=True)
            bad = sorted(k for k, vals in got.items() if any(unmeasured(v) for v in vals))
            if bad:
                raise RuntimeError(f"could not measure {', '.join(bad)}: "
                                   + '; '.join(f'{k} = {got[k][-1]!r}' for k in bad))
            for k, vals in got.items():
                if all(_numeric(v) for v in vals):
                    runs[k] = summarize(vals, now)
                    results[k] = runs[k]['median']
                else:                 # text or structured: the last run, with its count
                    runs[k] = {'n': len(vals), 'date_utc': now}
                    results[k] = vals[-1]
                runs[k]['module'] = name
                refreshed.add(k)
            ok_modules.add(name)
        except Exception as exc:  # report and keep going: one broken bench must not hide the rest
            traceback.print_exc()
            meta['errors'][name] = f'{type(exc).__name__}: {exc}'
        dt = round(time.monotonic() - t0, 1)
        meta['durations_s'][name] = dt
        print(f'[bench] {name}: {"ok" if name in ok_modules else "FAILED"} in {dt} s', flush=True)
        out_path.write_text(json.dumps(results, indent=2, sort_keys=True) + '\n')
    meta['total_s'] = round(time.monotonic() - t_all, 1)
    failed = sorted(meta['errors'])
    clean_full = not partial and not failed
    for k in [k for k in results if not k.startswith('_') and k not in refreshed]:
        mod = runs.get(k, {}).get('module')
        if (mod in ok_modules and not only) or (mod is None and clean_full):
            del results[k]            # no longer measured by any module
            runs.pop(k, None)
        else:
            runs[k]['stale'] = True
    for k in refreshed:
        runs[k].pop('stale', None)
    for k in [k for k in runs if k not in results]:
        del runs[k]
    meta['yardstick'] = _yardstick(results, machine)
    meta['stale_keys'] = sorted(k for k in runs if runs[k].get('stale'))
    if not failed:
        del meta['errors']
    out_path.write_text(json.dumps(results, indent=2, sort_keys=True) + '\n')
    (reports / 'bench.md').write_text('\n'.join(_table(results)) + '\n')
    print('[bench] durations [s]: ' + ', '.join(f'{k} {v}' for k, v in meta['durations_s'].items())
          + f"; total {meta['total_s']}")
    print(f'[bench] wrote {out_path} and {reports / "bench.md"}')
    if meta['stale_keys']:
        print(f"[bench] stale (not refreshed by this run): {', '.join(meta['stale_keys'])}")
    if failed:
        for name in failed:
            print(f"[bench] FAILED {name}: {meta['errors'][name]}", file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    rc = main()
    if '--reports' not in ' '.join(sys.argv[1:]):
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        import measured_table
        measured_table.main([])       # the README's table, also after a failed run (stale rows)
    sys.exit(rc)
