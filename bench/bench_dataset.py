"""Benchmarks of analyze_dataset (`make bench`; keys merged into reports/bench.json).

- ``dataset_files_per_s``: recordings analysed per second of wall time by
  :func:`bearing_diag.batch.run_batch` on every local core (process pool), over the shared
  real recordings (``../shared/data/real``: 5 CWRU at 12/48 kHz, 2 MFPT at 48.8 kHz, ~54 s
  of signal), node defaults, speed from the recordings; best of ``REPEATS`` runs (the
  machine is shared). Also ``dataset_signal_s_per_s`` (seconds of signal per second).
- ``dataset_speedup_1_to_2_workers``: wall time with 1 worker (in-process) / with 2 worker
  processes, same files; ``dataset_files_per_s_1_worker``, ``dataset_files_per_s_2_workers``.
  On a 2-core machine 2 is the ceiling; process start-up and the slowest file bound it.
- ``dataset_cpu_s_per_file``: CPU seconds (this process and its workers) per file, the
  load-independent cost; ``dataset_load_avg_1min`` says how busy the machine was (the wall
  time numbers above scale with it on a shared machine).

Run alone: ``python tools/bench.py dataset``.
"""
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'tools'))
from srcpath import add_source_paths  # noqa: E402

add_source_paths()

from bearing_diag.batch import find_inputs, run_batch  # noqa: E402

REAL = ROOT.parent / 'shared' / 'data' / 'real'
REPEATS = 2


def _files():
    files, _ = find_inputs([REAL])
    return [f for f in files if f.suffix == '.mat']


def _cpu_s():
    import resource
    return sum(getattr(resource.getrusage(w), f) for w in (resource.RUSAGE_SELF,
                                                           resource.RUSAGE_CHILDREN)
               for f in ('ru_utime', 'ru_stime'))


def _best(files, workers, cpu=None):
    best = float('inf')
    for _ in range(REPEATS):
        t, c = time.perf_counter(), _cpu_s()
        res = run_batch(files, workers=workers, progress=False)
        best = min(best, time.perf_counter() - t)
        if cpu is not None:
            cpu.append(_cpu_s() - c)
        bad = [r.error for r in res if r.error]
        if bad:
            raise RuntimeError('; '.join(bad))
    return best


def _signal_s(files):
    from bearing_bag.recordings import load_recording
    return sum(max(s.duration_s for s in load_recording(f).streams) for f in files)


def run() -> dict:
    files = _files()
    cores = os.cpu_count() or 1
    t_all = _best(files, cores)
    cpu = []
    t1 = _best(files, 1, cpu)
    t2 = t_all if cores == 2 else _best(files, 2)
    return {
        'dataset_files': len(files),
        'dataset_cores': cores,
        'dataset_files_per_s': round(len(files) / t_all, 2),
        'dataset_signal_s_per_s': round(_signal_s(files) / t_all, 1),
        'dataset_files_per_s_1_worker': round(len(files) / t1, 2),
        'dataset_files_per_s_2_workers': round(len(files) / t2, 2),
        'dataset_speedup_1_to_2_workers': round(t1 / t2, 2),
        'dataset_cpu_s_per_file': round(min(cpu) / len(files), 2),
        'dataset_load_avg_1min': round(os.getloadavg()[0], 1),
    }


if __name__ == '__main__':
    print(run())
