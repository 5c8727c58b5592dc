#!/usr/bin/env python3
"""`make bench`: run every bench/bench_*.py and merge the results.

Each module exposes ``run() -> dict`` (flat keys such as "sim_multibody_rtf"). The
merged dict goes to reports/bench.json, with the machine and the time of the run,
and a table to reports/bench.md (quoted in the README). A module that fails is
reported with its error and makes the run exit non-zero; the others still run.

Usage: python tools/bench.py [NAME ...]   (NAME = bench module without bench_, e.g. model)
"""
import importlib.util
import json
import os
import platform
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


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    mods = sorted((ROOT / 'bench').glob('bench_*.py'))
    if argv:
        mods = [m for m in mods if m.stem[len('bench_'):] in argv]
    REPORTS.mkdir(exist_ok=True)
    out_path = REPORTS / 'bench.json'
    results = json.loads(out_path.read_text()) if out_path.exists() and argv else {}
    results.setdefault('_meta', {}).update({'machine': _machine(),
                                            'date_utc': time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime())})
    failed = []
    for path in mods:
        name = path.stem
        print(f'[bench] {name} ...', flush=True)
        t0 = time.monotonic()
        try:
            spec = importlib.util.spec_from_file_location(name, path)
            mod = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(mod)
            res = mod.run()
            results.update(res)
            results['_meta'].setdefault('durations_s', {})[name] = round(time.monotonic() - t0, 1)
            for k, v in res.items():
                print(f'[bench]   {k} = {v}')
        except Exception as exc:  # report and keep going: one broken bench must not hide the rest
            traceback.print_exc()
            failed.append(name)
            results['_meta'].setdefault('errors', {})[name] = f'{type(exc).__name__}: {exc}'
        out_path.write_text(json.dumps(results, indent=2, sort_keys=True) + '\n')
    lines = ['# Benchmarks', '', f"Run {results['_meta']['date_utc']} on {results['_meta']['machine']}", '',
             '| key | value |', '|---|---|']
    for k in sorted(k for k in results if not k.startswith('_')):
        v = results[k]
        lines.append(f'| `{k}` | {json.dumps(v) if isinstance(v, (dict, list)) else v} |')
    (REPORTS / 'bench.md').write_text('\n'.join(lines) + '\n')
    print(f'[bench] wrote {out_path} and {REPORTS / "bench.md"}')
    if failed:
        print(f'[bench] FAILED: {", ".join(failed)}', file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
