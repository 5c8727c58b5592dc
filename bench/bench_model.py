"""Benchmark of the bearing model (bearing_sim.model): real-time factor, memory, accuracy.

Real-time factor = simulated seconds per wall-clock second, single process, the way the
simulation node drives it (0.1 s blocks, carried state), ER16K, 500 N, 2 mm outer-race
spall, 600 rpm (the fastest validation speed: the most ball passes per second). Each case
runs in its own subprocess so that its peak RSS is its own; a short warm-up block loads the
numba cache first (its time is reported as *_first_block_s). Peak memory: ``sim_peak_rss_mb``
(multibody) and ``sim_reduced_peak_rss_mb`` are the peak resident memory of the case's process
while the model runs (sampled from outside every 20 ms with psutil, and the process' own
resident memory after its last block: the larger; not ``ru_maxrss``, which Linux carries over
from the forked parent's image across exec); ``sim_import_rss_mb`` is the resident memory of such a
process after its imports, before a model exists, and ``sim_*_model_rss_mb`` the difference
(what building and running the model adds). ``sim_multibody_rtf`` is the
fast integrator at its default step (6.51 us), ``sim_multibody_rtf_step9u8`` the fast
integrator at ``max_step_s=9.8e-6`` (9.77 us; substeps over the defect), and
``sim_multibody_reference_rtf`` the reference integrator.

``sim_fast_vs_reference``: the fast integrator against the reference on the cases of
docs/model.md (healthy and 2 mm outer-race spall at 100 and 600 rpm, a 240 -> 400 rpm ramp,
an inner-race spall at 400 rpm, a ball spall at 600 rpm), in the published band:
housing-acceleration RMS [dB], SES lines at k x the defect's line [dB], cage slip [%
absolute], largest contact force [%]; and, as the scale of what the reference itself
resolves, the same figures of the reference at half its step (``ref_half_step``), and of
the fast integrator at 9.77 us (``fast_step_9u8``).
"""

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

_CASE = r'''
import json, sys, time
sys.path[:0] = [{sim!r}, {common!r}]
import numpy as np
import psutil
from bearing_sim.model import BearingModel, Defect, ModelConfig
import_rss = psutil.Process().memory_info().rss / 2 ** 20
mode, fs, dur, integ, max_step = {mode!r}, {fs!r}, {dur!r}, {integ!r}, {max_step!r}
w = 600.0 * 2 * np.pi / 60
t0 = time.perf_counter()
m = BearingModel(ModelConfig(mode=mode, output_rate_hz=fs, defect=Defect(), integrator=integ,
                             max_step_s=max_step))
n = int(round(0.1 * fs))
m.advance(n, [0.0, 1e6], [w, w])
first = time.perf_counter() - t0
t0 = time.perf_counter()
nb = int(round(dur / 0.1))
for _ in range(nb):
    m.advance(n, [0.0, 1e6], [w, w])
wall = time.perf_counter() - t0
# the resident memory now, the model and its buffers alive (ru_maxrss is no measure here: Linux
# keeps the high-water mark of the process image before exec, i.e. of the benchmark's parent)
print(json.dumps({{'rtf': nb * 0.1 / wall, 'first_block_s': first, 'import_rss_mb': import_rss,
                  'peak_rss_mb': psutil.Process().memory_info().rss / 2 ** 20}}))
'''


def _case(mode: str, fs: float, dur: float, integ: str = 'fast', max_step=None) -> dict:
    """One timed case in its own process; its resident memory sampled from here while it runs."""
    import time

    import psutil
    code = _CASE.format(sim=str(ROOT / 'bearing_sim'), common=str(ROOT / 'bearing_common'),
                        mode=mode, fs=fs, dur=dur, integ=integ, max_step=max_step)
    p = subprocess.Popen([sys.executable, '-c', code], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=dict(os.environ))
    peak, deadline = 0.0, time.monotonic() + 600
    proc = psutil.Process(p.pid)
    while p.poll() is None:
        try:
            peak = max(peak, proc.memory_info().rss / 2 ** 20)
        except psutil.Error:
            break
        if time.monotonic() > deadline:
            p.kill()
            raise RuntimeError(f'{mode} case ({integ}, {fs:g} Hz) took more than 600 s')
        time.sleep(0.02)
    out, err = p.communicate()
    if p.returncode != 0:
        raise RuntimeError(
            f'{mode} case ({integ}, {fs:g} Hz) exited {p.returncode}: {err[-1500:]}')
    res = json.loads(out.strip().splitlines()[-1])
    res['peak_rss_mb'] = max(res['peak_rss_mb'], peak)
    return res


# (name, defect kind or None, speed profile (t knots [s], rpm knots), settle [s], record [s])
ACCURACY_CASES = (
    ('healthy_100rpm', None, ([0.0, 1e6], [100.0, 100.0]), 0.2, 3.0),
    ('outer_race_100rpm', 'outer_race', ([0.0, 1e6], [100.0, 100.0]), 0.2, 3.0),
    ('healthy_600rpm', None, ([0.0, 1e6], [600.0, 600.0]), 0.2, 1.5),
    ('outer_race_600rpm', 'outer_race', ([0.0, 1e6], [600.0, 600.0]), 0.2, 1.5),
    ('outer_race_ramp_240_400rpm', 'outer_race', ([0.0, 0.2, 2.6], [240.0, 240.0, 400.0]), 0.2,
     2.4),
    ('inner_race_400rpm', 'inner_race', ([0.0, 1e6], [400.0, 400.0]), 0.2, 1.5),
    ('ball_600rpm', 'ball', ([0.0, 1e6], [600.0, 600.0]), 0.2, 1.5),
)
FS_ACCURACY = 25600.0
FAST_STEP_9U8 = 9.8e-6      # the fast integrator's longer step option (R = 4 at 25.6 kHz)


def _accuracy_figures(integrator, defect, knots, settle, dur, max_step_s=None):
    import math

    import numpy as np

    from bearing_sim.model import Defect, ModelConfig
    from bearing_sim.model.run import simulate
    from model_accuracy import run_figures
    cfg = ModelConfig(output_rate_hz=FS_ACCURACY,
                      defect=None if defect is None else Defect(kind=defect),
                      integrator=integrator, max_step_s=max_step_s)
    kt, rpm = knots
    kw = [r * 2 * math.pi / 60 for r in rpm]
    _, acc, st = simulate(cfg, kt, kw, settle + dur)
    i0 = int(round(settle * FS_ACCURACY))
    orders = cfg.bearing_data.fault_orders()
    order = {None: orders['BPFO'], 'outer_race': orders['BPFO'], 'inner_race': orders['BPFI'],
             'ball': 2 * orders['BSF']}[defect]
    shaft_hz = float(np.mean(np.interp(np.arange(i0, len(acc)) / FS_ACCURACY, kt, rpm))) / 60.0
    return run_figures(acc[i0:], {k: v[i0:] for k, v in st.items()}, cfg, order * shaft_hz)


def fast_vs_reference() -> dict:
    """Accuracy of the fast integrator against the reference (and of the reference at half its
    step against itself), per case; see the module docstring."""
    import sys
    for p in (ROOT / 'bearing_sim', ROOT / 'bearing_common', ROOT / 'bearing_diag',
              ROOT / 'tools'):
        if str(p) not in sys.path:
            sys.path.insert(0, str(p))
    from model_accuracy import compare_figures
    out = {}
    for name, defect, knots, settle, dur in ACCURACY_CASES:
        ref = _accuracy_figures('reference', defect, knots, settle, dur)
        fast = _accuracy_figures('fast', defect, knots, settle, dur)
        half = _accuracy_figures('reference', defect, knots, settle, dur, max_step_s=1.25e-6)
        fast9 = _accuracy_figures('fast', defect, knots, settle, dur, max_step_s=FAST_STEP_9U8)
        d = {k: round(v, 3) for k, v in compare_figures(fast, ref).items()}
        d['ref_half_step'] = {k: round(v, 3) for k, v in compare_figures(half, ref).items()}
        d['fast_step_9u8'] = {k: round(v, 3) for k, v in compare_figures(fast9, ref).items()}
        if 'ramp' in name:      # lines smeared by the speed change: the ramp's lines are orders
            for k in ('ses_1x_db', 'ses_2x_db', 'ses_3x_db'):
                d.pop(k)
                d['ref_half_step'].pop(k)
                d['fast_step_9u8'].pop(k)
        out[name] = d
    return out


def run() -> dict:
    mb = _case('multibody', 25600.0, 6.0)
    mb51 = _case('multibody', 51200.0, 3.0)
    mbref = _case('multibody', 25600.0, 3.0, 'reference')
    mb9 = _case('multibody', 25600.0, 6.0, 'fast', FAST_STEP_9U8)
    mb9_51 = _case('multibody', 51200.0, 3.0, 'fast', FAST_STEP_9U8)
    rd = _case('reduced', 25600.0, 20.0)
    rd51 = _case('reduced', 51200.0, 20.0)
    return {
        'sim_multibody_rtf': round(mb['rtf'], 2),
        'sim_multibody_rtf_51k2': round(mb51['rtf'], 2),
        'sim_multibody_reference_rtf': round(mbref['rtf'], 2),
        'sim_multibody_rtf_step9u8': round(mb9['rtf'], 2),
        'sim_multibody_rtf_51k2_step9u8': round(mb9_51['rtf'], 2),
        'sim_reduced_rtf': round(rd['rtf'], 1),
        'sim_reduced_rtf_51k2': round(rd51['rtf'], 1),
        'sim_peak_rss_mb': round(mb['peak_rss_mb'], 1),
        'sim_reduced_peak_rss_mb': round(rd['peak_rss_mb'], 1),
        'sim_import_rss_mb': round(min(mb['import_rss_mb'], rd['import_rss_mb']), 1),
        'sim_multibody_model_rss_mb': round(mb['peak_rss_mb'] - mb['import_rss_mb'], 1),
        'sim_reduced_model_rss_mb': round(rd['peak_rss_mb'] - rd['import_rss_mb'], 1),
        'sim_multibody_first_block_s': round(mb['first_block_s'], 2),
        'sim_fast_vs_reference': fast_vs_reference(),
    }


def plot_spectra(path) -> None:
    """The figure of docs/model.md: spectra (Welch) of the vertical housing acceleration, fast
    vs reference integrator, and the SES of the spalled bearing with its BPFO lines."""
    import math
    import sys
    for p in (ROOT / 'bearing_sim', ROOT / 'bearing_common', ROOT / 'bearing_diag',
              ROOT / 'tools'):
        if str(p) not in sys.path:
            sys.path.insert(0, str(p))
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    import numpy as np
    from scipy.signal import welch

    from bearing_diag.dsp.envelope import envelope_spectrum
    from bearing_sim.model import Defect, ModelConfig
    from bearing_sim.model.run import simulate
    from model_accuracy import housing_band_hz
    fig, ax = plt.subplots(1, 3, figsize=(16, 4.8))
    for col, (rpm, defect, dur) in enumerate(((600.0, 'outer_race', 1.5), (100.0, None, 3.0))):
        w = rpm * 2 * math.pi / 60
        for integ, style in (('reference', 'k-'), ('fast', 'C1--')):
            cfg = ModelConfig(output_rate_hz=FS_ACCURACY, integrator=integ,
                              defect=None if defect is None else Defect(kind=defect))
            _, acc, st = simulate(cfg, [0.0, 1e6], [w, w], 0.2 + dur)
            y = acc[int(0.2 * FS_ACCURACY):, 1]
            f, p = welch(y, FS_ACCURACY, nperseg=2048)
            band = f <= 0.4 * FS_ACCURACY
            ax[col].semilogy(f[band], p[band], style, lw=0.8,
                             label=f'{integ} (step {1e6 * _step(cfg):.2f} us)')
            if col == 0:
                lo, hi = housing_band_hz(cfg)
                fe, se = envelope_spectrum(y, FS_ACCURACY, lo, hi)
                keep = fe <= 150.0
                ax[2].plot(fe[keep], 10 * np.log10(se[keep]), style, lw=0.8, label=integ)
                bpfo = cfg.bearing_data.fault_orders()['BPFO'] * rpm / 60.0
        ax[col].set_title(f"{'2 mm outer-race spall' if defect else 'healthy'}, {rpm:.0f} rpm: "
                          'vertical housing acceleration')
        ax[col].set_xlabel('frequency [Hz] (published band 0 .. 0.4 fs)')
        ax[col].set_ylabel('PSD [(m/s^2)^2/Hz]')
        ax[col].legend(fontsize=8)
    for k in (1, 2, 3):
        ax[2].axvline(k * bpfo, color='C2', lw=0.6, ls=':')
    ax[2].set_title('SES (housing band), spall at 600 rpm; dotted: k x BPFO')
    ax[2].set_xlabel('frequency [Hz]')
    ax[2].set_ylabel('SES [dB re (m/s^2)^2]')
    ax[2].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)


def _step(cfg) -> float:
    from bearing_sim.model import BearingModel
    return BearingModel(cfg).dt_s


if __name__ == '__main__':
    if len(sys.argv) == 3 and sys.argv[1] == '--figure':
        plot_spectra(sys.argv[2])
    else:
        print(json.dumps(run(), indent=2))
