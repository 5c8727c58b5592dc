"""Benchmark of the bearing model (bearing_sim.model): real-time factor and memory.

Real-time factor = simulated seconds per wall-clock second, single process, the way the
simulation node drives it (0.1 s blocks, carried state), ER16K, 500 N, 2 mm outer-race
spall, 600 rpm (the fastest validation speed: the most ball passes per second). Each case
runs in its own subprocess so that its peak RSS is its own; a short warm-up block loads the
numba cache first (its time is reported as *_first_block_s).
"""

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

_CASE = r'''
import json, resource, sys, time
sys.path[:0] = [{sim!r}, {common!r}]
import numpy as np
from bearing_sim.model import BearingModel, Defect, ModelConfig
mode, fs, dur = {mode!r}, {fs!r}, {dur!r}
w = 600.0 * 2 * np.pi / 60
t0 = time.perf_counter()
m = BearingModel(ModelConfig(mode=mode, output_rate_hz=fs, defect=Defect()))
n = int(round(0.1 * fs))
m.advance(n, [0.0, 1e6], [w, w])
first = time.perf_counter() - t0
t0 = time.perf_counter()
nb = int(round(dur / 0.1))
for _ in range(nb):
    m.advance(n, [0.0, 1e6], [w, w])
wall = time.perf_counter() - t0
print(json.dumps({{'rtf': nb * 0.1 / wall, 'first_block_s': first,
                  'peak_rss_mb': resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}}))
'''


def _case(mode: str, fs: float, dur: float) -> dict:
    code = _CASE.format(sim=str(ROOT / 'bearing_sim'), common=str(ROOT / 'bearing_common'),
                        mode=mode, fs=fs, dur=dur)
    out = subprocess.run([sys.executable, '-c', code], check=True, capture_output=True, text=True,
                         env=dict(os.environ), timeout=600)
    return json.loads(out.stdout.strip().splitlines()[-1])


def run() -> dict:
    mb = _case('multibody', 25600.0, 6.0)
    mb51 = _case('multibody', 51200.0, 3.0)
    rd = _case('reduced', 25600.0, 20.0)
    rd51 = _case('reduced', 51200.0, 20.0)
    return {
        'sim_multibody_rtf': round(mb['rtf'], 2),
        'sim_multibody_rtf_51k2': round(mb51['rtf'], 2),
        'sim_reduced_rtf': round(rd['rtf'], 1),
        'sim_reduced_rtf_51k2': round(rd51['rtf'], 1),
        'sim_peak_rss_mb': round(mb['peak_rss_mb'], 1),
        'sim_reduced_peak_rss_mb': round(rd['peak_rss_mb'], 1),
        'sim_multibody_first_block_s': round(mb['first_block_s'], 2),
    }


if __name__ == '__main__':
    print(json.dumps(run(), indent=2))
