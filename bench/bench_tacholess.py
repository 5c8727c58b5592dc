"""Benchmark of the tacho-less speed estimate on the shared real recordings (`make bench`).

For every recording in ../shared/data/real (CWRU 12k drive end B007, IR007, OR007@6 at 0
and 1 HP, normal 48k; MFPT inner and outer race), first stream (drive end for CWRU), the
node's defaults (1 s window, automatic overlap, and the tail window of
:meth:`StreamDiagnoser.flush`), once with the recording's stated speed and once estimated
from the vibration by :class:`~bearing_diag.dsp.speed.TachoLessSpeed` (1-40 Hz):

- ``tacholess_speed_error_pct``: largest |estimate / stated speed - 1| over the locked
  windows of all recordings [%] (MFPT's 25 Hz is nominal: its shaft lines sit at
  24.76 / 24.83 Hz, so the MFPT part of this is mostly the nominal's own error);
  ``tacholess_speed_error_cwru_pct`` the same over the CWRU records (RPM measured);
- ``tacholess_windows_to_lock``: largest number of windows before the first locked one;
- ``tacholess_locked_share``: smallest share of locked windows in a recording;
- ``tacholess_verdicts_equal``: recordings whose detected fault types equal those with
  the speed given, of all (``tacholess_detail`` per recording: true rpm, first estimate,
  error %, windows to lock, detected types given / estimated);
- ``tacholess_bearings_equal``: the same over every monitored bearing of every recording,
  each on its own channel, as :func:`bearing_diag.batch.analyze_file` runs one node per
  bearing (CWRU: the drive-end SKF 6205 on ``drive_end``, the fan-end SKF 6203 on
  ``fan_end``), of all such pairs (``tacholess_bearings_detail``: record/bearing, detected
  types given / estimated);
- ``tacholess_ms_per_window`` [ms]: the tracker's CPU time per window (best of 5) on a
  CWRU 12 kHz 2-channel 16384-sample, a 48 kHz and a 48.8 kHz 65536-sample window, next to the
  harmonic-sum estimate it replaces (``..._harmonic_sum``) and the window's analysis itself
  (``..._analysis``, :func:`analyze_window` with fault search): the tracker runs only when
  no speed input exists, once per window.

and on simulated records of the CWRU stand (``config/rigs/cwru_stand.yaml``, bearing_sim's
:func:`~bearing_sim.record.simulate_recording`, the multibody model, 3 s after 0.5 s
settling, 12 kHz, seed 0) at every load setting of the rig file (0-3 hp: 1797, 1772, 1750,
1730 rpm), every EDM size (0.007, 0.014, 0.021 in) of an outer-race (6 o'clock), inner-race
and ball defect (its pit on the ball's rolling track, so that it strikes: the rig file puts
the stand's off it) and a healthy bearing, in the drive-end SKF 6205 and in the fan-end SKF 6203
(80 records), the same two runs over the stream's three channels with the faulty bearing's
fault orders:

- ``tacholess_sim_verdicts_equal``: records whose detected fault types equal those with
  the speed given, of all;
- ``tacholess_sim_verdicts_right``: records whose detected fault types, without a speed, are
  exactly the defect's (BPFO, BPFI, BSF; none for healthy), of all;
- ``tacholess_sim_speed_error_pct``: largest |estimate / true - 1| over their locked
  windows [%] (the model's shaft speed is exact);
- ``tacholess_sim_uncertainty_covers``: locked windows whose error is within the
  estimator's stated uncertainty (``SpeedInfo.uncertainty``), of all locked windows;
- ``tacholess_sim_locked_share``: smallest share of locked windows in a record;
- ``tacholess_sim_detail``: per record (``<bearing>/<load>/<label>``) true rpm, largest
  error %, locked windows, the sources that decided, detected types given / estimated.

Run alone: ``python tools/bench.py tacholess``.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'tools'))
from srcpath import add_source_paths  # noqa: E402

add_source_paths()

from bearing_bag.recordings import load_recording  # noqa: E402
from bearing_common.catalog import load_bearing  # noqa: E402
from bearing_common.units import INCH_M  # noqa: E402
from bearing_diag.dsp.analysis import (  # noqa: E402
    AnalysisConfig,
    analyze_window,
    detected_fault_types,
    diagnose_with_and_without_speed,
)
from bearing_diag.dsp.spectrum import amplitude_spectrum  # noqa: E402
from bearing_diag.dsp.speed import TachoLessSpeed, estimate_shaft_hz  # noqa: E402

REAL = ROOT.parent / 'shared' / 'data' / 'real'
#: Simulated records: conditions, EDM diameters [in], rig bearings and length [s] (3 s: MFPT's
#: length, 5 windows).
SIM_CONDITIONS = ('outer_race', 'inner_race', 'ball', 'healthy')
SIM_SIZES_IN = (0.007, 0.014, 0.021)
SIM_BEARINGS = ('drive_end', 'fan_end')
SIM_DURATION_S = 3.0
#: The fault type a defect should be declared as.
EXPECTED = {'outer_race': ['BPFO'], 'inner_race': ['BPFI'], 'ball': ['BSF'], 'healthy': []}

def _recordings():
    for p in sorted(REAL.glob('*/*.mat')):
        rec = load_recording(p)
        s = rec.streams[0]
        yield p.stem, rec, s


def _best_ms(fn, repeat=5):
    """CPU time of one call [ms], best of ``repeat`` (process time: the machine is shared,
    and these single-threaded steps are what the node pays per window)."""
    best = float('inf')
    for _ in range(repeat):
        t = time.process_time()
        fn()
        best = min(best, time.process_time() - t)
    return 1e3 * best


def _both_modes(rec, stream=None):
    """``(orders, shaft_hz, given, estimated)``: the node's pipeline over a record's stream
    (the first by default) with the record's speed given and without any speed input."""
    s = stream if stream is not None else rec.streams[0]
    orders = load_bearing(rec.bearing).fault_orders()
    shaft = rec.shaft_speed_rad_s / (2 * np.pi)
    given, est = diagnose_with_and_without_speed(s.data_m_s2, s.sample_rate_hz, orders, shaft)
    return orders, shaft, given, est


def _sim_records():
    """Simulated CWRU-stand records: every bearing, load setting, condition and size."""
    from bearing_sim.record import RecordSettings, simulate_recording
    from bearing_sim.rig.rig_file import load_rig
    rig = load_rig('cwru_stand')
    for bearing in SIM_BEARINGS:
        for load in [s.name for s in rig.loads]:
            for cond in SIM_CONDITIONS:
                for size in (SIM_SIZES_IN if cond != 'healthy' else (None,)):
                    rec = simulate_recording(rig, RecordSettings(
                        condition=cond, load=load, bearing=bearing, duration_s=SIM_DURATION_S,
                        seed=0, defect_diameter_m=None if size is None else size * INCH_M,
                        # a ball pit on its rolling track, which strikes (the rig file puts
                        # the stand's off it: docs/rig_file.md, cwru_stand)
                        defect_track_offset_m=0.0 if cond == 'ball' else None))
                    yield (f'{bearing}/{load}/{rec.provenance["fault_label"]}', EXPECTED[cond],
                           rec)


def run_simulated() -> dict:
    """The ``tacholess_sim_*`` keys (see the module docstring)."""
    detail, errs, share, equal, right, covered, n_locked = {}, [], [], 0, 0, 0, 0
    for name, expected, rec in _sim_records():
        _, shaft, given, est = _both_modes(rec)
        locked = [r.speed for r, _ in est if r.speed.shaft_hz > 0]
        e = [abs(sp.shaft_hz / shaft - 1) for sp in locked]
        covered += sum(err <= sp.uncertainty for err, sp in zip(e, locked))
        n_locked += len(locked)
        dg, de = detected_fault_types(given), detected_fault_types(est)
        equal += dg == de
        right += de == expected
        errs += e
        share.append(len(locked) / max(1, len(est)))
        detail[name] = {'true_rpm': round(60 * shaft, 1),
                        'max_error_pct': round(100 * max(e), 3) if e else None,
                        'locked_windows': f'{len(locked)}/{len(est)}',
                        'sources': sorted({sp.estimate.source for sp in locked
                                           if sp.estimate is not None}),
                        'detected_given': dg, 'detected_estimated': de}
    return {
        'tacholess_sim_verdicts_equal': f'{equal}/{len(detail)}',
        'tacholess_sim_verdicts_right': f'{right}/{len(detail)}',
        'tacholess_sim_speed_error_pct': round(100 * max(errs), 3) if errs else None,
        'tacholess_sim_uncertainty_covers': f'{covered}/{n_locked}',
        'tacholess_sim_locked_share': round(min(share), 3),
        'tacholess_sim_detail': detail,
    }


def run_bearings() -> dict:
    """The ``tacholess_bearings_*`` keys (see the module docstring)."""
    from bearing_diag.batch import Settings, analyze_file
    detail, equal = {}, 0
    for p in sorted(REAL.glob('*/*.mat')):
        given = analyze_file(p, Settings(speed='given'))
        est = analyze_file(p, Settings(speed='estimate'))
        for bg, be in zip(given.bearings, est.bearings):
            dg, de = bg.detected, be.detected
            equal += dg == de
            detail[f'{p.stem}/{bg.bearing}'] = {'detected_given': dg, 'detected_estimated': de}
    return {'tacholess_bearings_equal': f'{equal}/{len(detail)}',
            'tacholess_bearings_detail': detail}


def run() -> dict:
    detail, errs, errs_cwru, to_lock, share, equal = {}, [], [], [], [], 0
    windows = {}
    for name, rec, s in _recordings():
        orders, shaft, given, est = _both_modes(rec, s)
        x, fs = s.data_m_s2, s.sample_rate_hz
        hz = [r.speed.shaft_hz for r, _ in est]
        locked = [h for h in hz if h > 0]
        e = [100 * abs(h / shaft - 1) for h in locked]
        first = next((i for i, h in enumerate(hz) if h > 0), len(hz))
        dg, de = detected_fault_types(given), detected_fault_types(est)
        equal += dg == de
        errs += e
        if 'cwru' in str(REAL / name) or name.startswith(('12k', 'normal')):
            errs_cwru += e
        to_lock.append(first + 1)
        share.append(len(locked) / max(1, len(hz)))
        detail[name] = {'true_rpm': round(60 * shaft, 1),
                        'first_estimate_rpm': round(60 * locked[0], 1) if locked else None,
                        'first_error_pct': (round(100 * (locked[0] / shaft - 1), 3) if locked
                                            else None),
                        'max_error_pct': round(max(e), 3) if e else None,
                        'windows_to_lock': first + 1, 'windows': len(hz),
                        'locked_windows': len(locked),
                        'detected_given': dg, 'detected_estimated': de}
        if fs not in windows:
            n = 1 << int(np.ceil(np.log2(fs)))
            windows[fs] = (x[:, :n], orders, shaft)
    ms = {}
    for fs, (w, orders, shaft) in sorted(windows.items()):
        key = f'{fs / 1000:g}k'
        tr = TachoLessSpeed(1.0, 40.0, orders)
        ms[key] = {
            'tracker': round(_best_ms(lambda: tr.update(w, fs)), 2),
            'harmonic_sum': round(_best_ms(lambda: estimate_shaft_hz(
                *amplitude_spectrum(w[0], fs, dtype=np.float32), 1.0, 40.0)), 2),
            'analysis': round(
                _best_ms(lambda: analyze_window(w, fs, 0.0, AnalysisConfig(), orders, shaft)), 2),
        }
    return {
        'tacholess_speed_error_pct': round(max(errs), 3),
        'tacholess_speed_error_cwru_pct': round(max(errs_cwru), 3),
        'tacholess_windows_to_lock': int(max(to_lock)),
        'tacholess_locked_share': round(min(share), 3),
        'tacholess_verdicts_equal': f'{equal}/{len(detail)}',
        'tacholess_ms_per_window': ms,
        'tacholess_detail': detail,
        **run_bearings(),
        **run_simulated(),
    }


if __name__ == '__main__':
    import json
    print(json.dumps(run(), indent=2))
