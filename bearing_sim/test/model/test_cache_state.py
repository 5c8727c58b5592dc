"""The model's output does not depend on numba's on-disk cache state.

A kernel compiled in a process and the same kernel loaded from numba's cache (cache=True)
must give the same bits, or "same seed, same bits" holds only within one cache state. Each run
is a separate process with its own NUMBA_CACHE_DIR: the first one compiles into the empty
directory, the second one loads what the first one wrote.
"""

import os
import subprocess
import sys

import pytest

_RUN = r'''
import hashlib
import numpy as np
from bearing_sim.model import Defect, ModelConfig
from bearing_sim.model.run import simulate
import sys
# 2 mm outer-race spall: the multibody fast integrator (the default), the reference, the reduced
cases = {'fast': (ModelConfig(defect=Defect()), 0.05),
         # a CWRU-stand ball spall: SKF 6205 at 48 kHz
         'fast_6205': (ModelConfig(bearing='SKF_6205_2RS', output_rate_hz=48000.0,
                                   radial_load_n=400.0,
                                   defect=Defect(kind='ball', diameter_m=5.3e-4,
                                                 depth_m=2.8e-4)), 0.03),
         'reference': (ModelConfig(defect=Defect(), integrator='reference'), 0.01),
         'reduced': (ModelConfig(defect=Defect(), mode='reduced'), 0.05)}
for c, dur in (cases[k] for k in sys.argv[1:]):
    _, a, _ = simulate(c, np.array([0.0, 1.0]), np.array([40.0, 40.0]), dur, keep_states=False)
    print(a.shape[0], hashlib.sha256(a.tobytes()).hexdigest())
'''


def _run(cache_dir, kernels) -> list:
    """Each simulation's sample count and acceleration digest, from a process of its own."""
    from srcpath import PACKAGES, ROOT
    env = dict(os.environ)
    env['NUMBA_CACHE_DIR'] = str(cache_dir)
    env['PYTHONPATH'] = os.pathsep.join([str(ROOT / p) for p in PACKAGES]
                                        + [env.get('PYTHONPATH', '')])
    r = subprocess.run([sys.executable, '-c', _RUN, *kernels], capture_output=True, text=True,
                       timeout=900, env=env)
    assert r.returncode == 0, r.stderr
    return r.stdout.split('\n')[:-1]


@pytest.mark.slow
@pytest.mark.parametrize('kernels, samples', [
    (('fast', 'reference', 'reduced'), [2560, 512, 2560]),
    # the reduced model compiled alone, and before the fast integrator: with 'reassoc' its
    # fresh compile and its cache load differed, and so did the fast integrator after it
    (('reduced', 'fast'), [2560, 2560]),
])
def test_model_same_bits_compiled_and_cached(tmp_path, kernels, samples):
    cache = tmp_path / 'numba'
    compiled = _run(cache, kernels)
    assert len(list(cache.rglob('*.nbc'))) >= len(kernels), 'the first run wrote no numba cache'
    cached = _run(cache, kernels)
    # 51.2 kHz output: each run returned all of its samples
    assert [int(line.split()[0]) for line in compiled] == samples
    assert cached == compiled


@pytest.mark.slow
def test_model_same_bits_whatever_the_process_compiled_before(tmp_path):
    """The fast integrator's bits compiled after the reduced model and the reference, and
    compiled alone in another cache: with fused multiply-adds allowed they differed."""
    after = _run(tmp_path / 'a', ('reduced', 'reference', 'fast_6205'))[-1]
    alone = _run(tmp_path / 'b', ('fast_6205',))[0]
    assert int(alone.split()[0]) == 1440
    assert after == alone


_FASTMATH_CALLER = r'''
from numba import njit
from bearing_sim.model.defect_geometry import contact_drop


@njit(fastmath=True)
def caller(s):
    return contact_drop(s, 1e-3, 2e-4, 5e-3, 1e-4)


print(caller(1e-4))
'''


@pytest.mark.slow
def test_model_same_bits_whatever_compiled_the_defect_geometry_first(tmp_path):
    """The spall's drop (defect_geometry.contact_drop) first compiled by another caller under
    fastmath=True, in the cache the model then runs from: as a separately compiled callee its
    cached code was that caller's, and the model kernels linked it (the reduced model's bits
    differed from a clean cache's; a cache left by an older checkout did the same). Inlined
    into each kernel, it no longer matters."""
    from srcpath import PACKAGES, ROOT
    cache = tmp_path / 'poisoned'
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache),
               PYTHONPATH=os.pathsep.join([str(ROOT / p) for p in PACKAGES]
                                          + [os.environ.get('PYTHONPATH', '')]))
    r = subprocess.run([sys.executable, '-c', _FASTMATH_CALLER], capture_output=True,
                       text=True, timeout=300, env=env)
    assert r.returncode == 0, r.stderr
    assert float(r.stdout) > 0.0                   # the caller reached the spall: it compiled
    kernels = ('reduced', 'fast')
    assert _run(cache, kernels) == _run(tmp_path / 'clean', kernels)
