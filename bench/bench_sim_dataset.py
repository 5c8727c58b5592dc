"""Benchmarks of simulate_dataset (`make bench`; keys merged into reports/bench.json).

Each measurement runs :func:`bearing_sim.dataset.run_dataset` in a fresh Python process (so its
memory and its children's are its own) on cases of the shipped CWRU-stand matrix
(``bearing_sim/config/datasets/cwru_stand.yaml``: 12 kHz streams, 48 kHz model rate), after
one short warm-up case in the same process (numba's cache loaded):

- ``dataset_sim_s_per_s_reduced``: simulated seconds (settling included) per wall second, one
  worker (in-process, so per core), reduced model, ``REDUCED_CASES`` cases of 3 + 0.5 s, bags
  written.
- ``dataset_sim_s_per_s_multibody``: the same for the multibody model (fast integrator), 2 cases
  of 1 + 0.2 s.
- ``dataset_sim_speedup_1_to_2_workers``: wall time of the reduced cases with 1 worker / with 2
  worker processes (process pool start-up and imports included, as a user sees them). On a
  2-core machine shared with other jobs 2 is the ceiling.
- ``dataset_sim_worker_peak_rss_mb_reduced`` / ``_multibody``: peak resident memory of one
  worker (``ru_maxrss`` of the in-process run: imports, model, chain and one record's arrays).
- ``dataset_sim_s_per_cpu_s_reduced`` / ``_multibody``: simulated seconds per CPU second of the
  1-worker run, the load-independent cost (the wall-time figures above scale with the load).
- ``dataset_sim_load_avg_1min``: how busy the machine was.

Run alone: ``python tools/bench.py sim_dataset``.
"""
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REDUCED_CASES = 16

_CHILD = r'''
import json, resource, sys, time
sys.path.insert(0, sys.argv[1] + '/tools')
from srcpath import add_source_paths
add_source_paths()
from bearing_sim.dataset import expand, parse_matrix, run_dataset
mode, n, dur, settle, workers, out = sys.argv[2], int(sys.argv[3]), float(sys.argv[4]), \
    float(sys.argv[5]), int(sys.argv[6]), sys.argv[7]
base = {'rig': 'cwru_stand', 'conditions': ['healthy', 'inner_race', 'outer_race', 'ball'],
        'defect_sizes_in': [0.007, 0.014, 0.021], 'defect_clocks': [6],
        'loads': ['0 hp', '1 hp', '2 hp', '3 hp'],
        'model_mode': mode, 'rate_hz': 12000.0}
warm = expand(parse_matrix(dict(base, conditions=['outer_race'], defect_sizes_in=[0.014],
                                loads=['0 hp'], duration_s=0.1, settle_s=0.0)))
run_dataset(warm, out + '/warm', workers=1)
cases = expand(parse_matrix(dict(base, duration_s=dur, settle_s=settle, seed_base=7)))[:n]
def cpu():
    return sum(getattr(resource.getrusage(w), f)
               for w in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)
               for f in ('ru_utime', 'ru_stime'))
t, c = time.perf_counter(), cpu()
res = run_dataset(cases, out + '/run', workers=workers)
wall, cpu_s = time.perf_counter() - t, cpu() - c
bad = [r.error for r in res if r.error]
print(json.dumps({'wall_s': wall, 'cpu_s': cpu_s, 'sim_s': sum(c.simulated_s for c in cases),
                  'errors': bad,
                  'self_rss_mb': resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
                  'child_rss_mb':
                      resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0}))
'''


def _measure(mode, n, dur, settle, workers):
    with tempfile.TemporaryDirectory(prefix='bench_sim_dataset_') as d:
        r = subprocess.run([sys.executable, '-c', _CHILD, str(ROOT), mode, str(n), str(dur),
                            str(settle),
                            str(workers), d], capture_output=True, text=True, timeout=1800)
    if r.returncode != 0:
        raise RuntimeError(f'run_dataset ({mode}, {workers} workers) failed: {r.stderr[-2000:]}')
    out = json.loads(r.stdout.strip().splitlines()[-1])
    if out['errors']:
        raise RuntimeError('; '.join(out['errors'][:3]))
    return out


def run() -> dict:
    red1 = _measure('reduced', REDUCED_CASES, 3.0, 0.5, 1)
    red2 = _measure('reduced', REDUCED_CASES, 3.0, 0.5, 2)
    mb = _measure('multibody', 2, 1.0, 0.2, 1)
    return {
        'dataset_sim_s_per_s_reduced': round(red1['sim_s'] / red1['wall_s'], 2),
        'dataset_sim_s_per_s_multibody': round(mb['sim_s'] / mb['wall_s'], 3),
        'dataset_sim_speedup_1_to_2_workers': round(red1['wall_s'] / red2['wall_s'], 2),
        'dataset_sim_s_per_s_reduced_2_workers': round(red2['sim_s'] / red2['wall_s'], 2),
        'dataset_sim_s_per_cpu_s_reduced': round(red1['sim_s'] / red1['cpu_s'], 2),
        'dataset_sim_s_per_cpu_s_multibody': round(mb['sim_s'] / mb['cpu_s'], 3),
        'dataset_sim_worker_peak_rss_mb_reduced': round(red1['self_rss_mb'], 1),
        'dataset_sim_worker_peak_rss_mb_multibody': round(mb['self_rss_mb'], 1),
        'dataset_sim_load_avg_1min': round(os.getloadavg()[0], 1),
    }


if __name__ == '__main__':
    print(run())
