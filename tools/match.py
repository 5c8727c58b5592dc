#!/usr/bin/env python3
"""`make match`: each real CWRU record against its simulated twin, by the same statistics.

For every ``.mat`` record in ``../shared/data/real/cwru`` the twin is simulated with the
``cwru_stand`` rig (same condition, defect size and clock position, motor load, speed and
sample rate; ``bearing_sim.record.simulate_record``) into a bag folder laid out as
``bag_convert`` writes the real one. Both then go through

- the diagnostic node's pipeline over a whole recording (:func:`bearing_diag.batch.analyze_file`,
  what ``analyze_dataset`` runs): the verdict for the drive-end bearing, the fault line
  (median over the windows that declare it);
- the record statistics of the drive-end channel (:mod:`bearing_diag.dsp.record_stats`).

The comparisons and their tolerances are :data:`TOLERANCES` (docs/match.md says where each
comes from). Writes reports/match.json, reports/match.md and one figure per record
(reports/figures/match_<record>.png: spectrum, squared envelope spectrum and 0.1 s of the
waveform, real beside simulated).

Usage: python tools/match.py [--data DIR] [--reports DIR] [--duration S] [--seed N] [RECORD ...]
(RECORD: a file stem, e.g. 12k_Drive_End_OR007@6_0_130; all when none)
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
import tempfile
import time
from pathlib import Path
from typing import List, Optional

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'tools'))
from srcpath import add_source_paths  # noqa: E402

add_source_paths()

from bearing_bag.recordings import load_cwru  # noqa: E402
from bearing_bag.streams import read_channel  # noqa: E402
from bearing_common.catalog import load_bearing  # noqa: E402
from bearing_diag.batch import analyze_file  # noqa: E402
from bearing_diag.dsp.envelope import envelope_spectrum  # noqa: E402
from bearing_diag.dsp.record_stats import SES_BAND_HZ, G, record_statistics  # noqa: E402

DATA = ROOT.parent / 'shared' / 'data' / 'real' / 'cwru'
CHANNEL = 'drive_end'
RIG = 'cwru_stand'
FAULT_TYPE = {'outer_race': 'BPFO', 'inner_race': 'BPFI', 'ball': 'BSF'}

#: The comparisons (the issue's acceptance, docs/match.md): fault line [relative], RMS [dB],
#: kurtosis and crest factor [relative], SES lines at 1x..3x [dB], band powers [dB] where the
#: real band holds at least BAND_MIN_SHARE of the record's power.
TOLERANCES = {'fault_line_rel': 0.005, 'rms_db': 3.0, 'kurtosis_rel': 0.30, 'crest_rel': 0.30,
              'ses_line_db': 6.0, 'band_db': 6.0}
BAND_MIN_SHARE = 0.05

_NAME = re.compile(r'^(?P<fs>\d+)k_Drive_End_(?P<kind>OR|IR|B)(?P<size>\d{3})'
                   r'(?:@(?P<clock>\d+))?_(?P<hp>\d)_\d+$')
_NORMAL = re.compile(r'^normal_(?P<hp>\d)_\d+$')


def twin_spec(path: Path) -> dict:
    """What the twin of a real CWRU drive-end record must be (from its name and its data).

    Returns
    -------
    dict
        ``condition``, ``defect_size_in`` [in], ``defect_clock`` (outer race; else None),
        ``load_hp`` [hp], ``rpm`` (the record's), ``rate_hz``, ``duration_s``.
    """
    rec = load_cwru(path)
    x, fs = rec.channel(CHANNEL)
    m, n = _NAME.match(path.stem), _NORMAL.match(path.stem)
    if not (m or n):
        raise ValueError(f'{path.name}: not a CWRU drive-end or normal record name')
    g = (m or n).groupdict()
    kind = g.get('kind')
    return {'record': path.stem, 'condition': rec.condition,
            'defect_size_in': int(g['size']) / 1000.0 if kind else 0.0,
            'defect_clock': int(g['clock']) if g.get('clock') else None,
            'load_hp': int(g['hp']), 'rpm': rec.shaft_hz * 60.0, 'rate_hz': fs,
            'duration_s': x.size / fs, 'bearing': rec.bearing}


def diagnose(path: Path, fault: Optional[str]) -> dict:
    """The node's verdict on the drive-end bearing of an input, its fault line, any alarm
    elsewhere."""
    r = analyze_file(path)
    if r.error:
        raise RuntimeError(r.error)
    lines = [v.measured_hz for v in r.verdicts
             if (v.detected and v.fault_type == fault and v.channel == CHANNEL
                 and v.measured_hz > 0)]
    return {'predicted': r.predicted, 'alarms': dict(r.alarms), 'windows': r.windows,
            'fault_line_hz': float(np.median(lines)) if lines else None,
            'alarms_any_bearing': {b.bearing: b.predicted for b in r.bearings}}


def _db(a: float, b: float) -> float:
    return 10.0 * math.log10(a / b) if a > 0 and b > 0 else float('nan')


def compare(spec: dict, real: dict, sim: dict, real_diag: dict, sim_diag: dict) -> List[dict]:
    """Every comparison of one record with its twin: name, real, simulated, error, tolerance,
    pass."""
    t = TOLERANCES
    out = []

    def check(name, r, s, err, tol, ok, unit=''):
        out.append({'check': name, 'real': r, 'simulated': s, 'error': err, 'tolerance': tol,
                    'unit': unit, 'pass': bool(ok)})

    check('verdict', real_diag['predicted'], sim_diag['predicted'], None, 'identical',
          real_diag['predicted'] == sim_diag['predicted'])
    if spec['condition'] == 'healthy':
        check('no alarm (twin)', 'healthy', sim_diag['predicted'], None, 'healthy',
              sim_diag['predicted'] == 'healthy')
    fr, fsim = real_diag['fault_line_hz'], sim_diag['fault_line_hz']
    if fr is not None:
        e = (fsim / fr - 1.0) if fsim else float('nan')
        check('fault line', fr, fsim, e, t['fault_line_rel'],
              fsim is not None and abs(e) <= t['fault_line_rel'], 'Hz')
    e = 20.0 * math.log10(sim['rms_m_s2'] / real['rms_m_s2'])
    check('RMS', real['rms_g'], sim['rms_g'], e, t['rms_db'], abs(e) <= t['rms_db'], 'g / dB')
    for key, name in (('kurtosis', 'kurtosis'), ('crest_factor', 'crest factor')):
        e = sim[key] / real[key] - 1.0
        tol = t['kurtosis_rel'] if key == 'kurtosis' else t['crest_rel']
        check(name, real[key], sim[key], e, tol, abs(e) <= tol)
    if spec['condition'] != 'healthy':
        for h, (r_db, s_db) in enumerate(zip(real['ses_line_db'], sim['ses_line_db']), start=1):
            e = s_db - r_db
            check(f'SES line {h}x', r_db, s_db, e, t['ses_line_db'], abs(e) <= t['ses_line_db'],
                  'dB')
    for (lo, hi), pr, ps, share in zip(real['bands_hz'], real['band_power_m2_s4'],
                                       sim['band_power_m2_s4'], real['band_share']):
        if share < BAND_MIN_SHARE:
            continue
        e = _db(ps, pr)
        check(f'band {lo / 1000:g}-{hi / 1000:g} kHz', share,
              sim['band_share'][real['bands_hz'].index([lo, hi])],
              e, t['band_db'], abs(e) <= t['band_db'], 'share / dB')
    return out


def twin_settings(spec: dict, rig, seed: int = 0, duration_s: Optional[float] = None):
    """The :class:`bearing_sim.record.RecordSettings` of the twin of ``spec`` on the loaded
    ``rig``."""
    from bearing_common.units import INCH_M
    from bearing_sim.record import RecordSettings
    return RecordSettings(condition=spec['condition'],
                          defect_diameter_m=(spec['defect_size_in'] * INCH_M
                                             if spec['defect_size_in'] else None),
                          defect_clock=spec['defect_clock'], load=f"{spec['load_hp']} hp",
                          duration_s=duration_s or spec['duration_s'], seed=seed,
                          rates_hz={st.sensor_id: spec['rate_hz'] for st in rig.config.streams},
                          motor_speed_rpm=spec['rpm'] * rig.config.gearbox.motor_ratio)


def simulate_twin(spec: dict, out: Path, rig: str = RIG, seed: int = 0,
                  duration_s: Optional[float] = None) -> Path:
    """Simulate the twin of ``spec`` (same condition, size, position, load, speed, rate) into the
    bag ``out``."""
    from bearing_bag.convert import recording_to_bag
    from bearing_sim.record import simulate_recording
    from bearing_sim.rig.rig_file import load_rig
    r = load_rig(rig)
    recording_to_bag(
        simulate_recording(r, twin_settings(spec, r, seed, duration_s), rig_name=rig), out)
    return out


def flat_path_statistics(spec: dict, fault_hz: float, rig: str = RIG, seed: int = 0,
                         duration_s: Optional[float] = None) -> dict:
    """Record statistics of the twin with a flat drive-end path (no modes, gain 1, no noise): what
    the bearing model and its mount give at the housing before the fitted path shapes them."""
    import dataclasses

    from bearing_sim.calibration import flat_path
    from bearing_sim.record import simulate_recording
    from bearing_sim.rig.rig_file import load_rig
    r = load_rig(rig)
    k = next(i for s in r.config.streams
             for c, i in zip(s.channel_names, r.config.channel_paths(s)) if c == CHANNEL)
    paths = list(r.config.paths)
    paths[k] = flat_path(paths[k])
    r = dataclasses.replace(r, config=dataclasses.replace(r.config, paths=tuple(paths)))
    s = dataclasses.replace(twin_settings(spec, r, seed, duration_s), sensor_noise=False)
    x, fs = simulate_recording(r, s).channel(CHANNEL)
    return record_statistics(x, fs, fault_hz)


def median_psd(x, fs: float, band_hz=(500.0, 5400.0)) -> float:
    """Median of a record's Welch PSD (10 Hz bins) in a band [(m/s^2)^2/Hz]: its broadband
    floor."""
    from bearing_sim.calibration import record_psd
    f, p = record_psd(x, fs)
    return float(np.median(p[(f >= band_hz[0]) & (f < min(band_hz[1], 0.45 * fs))]))


def resonances(x, fs: float, max_modes: int = 4, band_hz=(500.0, 5400.0)) -> List[dict]:
    """Modal peak picking on a record's smoothed PSD (:func:`bearing_sim.calibration.pick_modes`):
    frequency [Hz], damping (half-power), height over its base [dB], participation relative to the
    largest (``p ~ 2 zeta sqrt(height)``)."""
    from bearing_sim.calibration import log_median, pick_modes, record_psd
    f, p = record_psd(x, fs)
    fr, z, h = pick_modes(f, log_median(f, p), max_modes,
                          band_hz=(band_hz[0], min(band_hz[1], 0.45 * fs)))
    part = [2 * zz * math.sqrt(hh) for zz, hh in zip(z, h)]
    top = max(part) if part else 1.0
    return [{'frequency_hz': float(a), 'damping': float(b), 'height_db': float(10 * math.log10(c)),
             'relative_participation': float(q / top)} for a, b, c, q in zip(fr, z, h, part)]


def match_record(path: Path, work: Path, rig: str = RIG, seed: int = 0,
                 duration_s: Optional[float] = None, figure: Optional[Path] = None) -> dict:
    """Simulate the twin of one real record and compare the two (the dict of
    reports/match.json)."""
    spec = twin_spec(path)
    fault = FAULT_TYPE.get(spec['condition'])
    t0 = time.perf_counter()
    bag = simulate_twin(spec, work / f'twin_{spec["record"]}', rig, seed, duration_s)
    sim_s = time.perf_counter() - t0
    x_real, fs_real = load_cwru(path).channel(CHANNEL)
    x_sim, fs_sim, _ = read_channel(bag, CHANNEL)
    shaft_hz = spec['rpm'] / 60.0
    ff = load_bearing(spec['bearing']).fault_frequencies_hz(shaft_hz)
    f_hz = ff[fault] if fault else ff['BPFO']
    real = record_statistics(x_real, fs_real, f_hz)
    sim = record_statistics(x_sim, fs_sim, f_hz)
    real_diag, sim_diag = diagnose(path, fault), diagnose(bag, fault)
    checks = compare(spec, real, sim, real_diag, sim_diag)
    flat = flat_path_statistics(spec, f_hz, rig, seed, duration_s)
    if figure is not None:
        fig_pair(x_real, fs_real, x_sim, fs_sim, f_hz, fault or 'BPFO', spec, figure)
    return {'record': spec['record'], 'spec': spec, 'fault_type': fault, 'fault_hz': f_hz,
            'real': real, 'simulated': sim, 'simulated_flat_path': flat,
            'real_resonances': resonances(x_real, fs_real),
            'real_floor_psd': median_psd(x_real, fs_real),
            'real_diag': real_diag, 'simulated_diag': sim_diag,
            'checks': checks, 'within_tolerance': all(c['pass'] for c in checks),
            'simulation_wall_s': round(sim_s, 1), 'figure': figure.name if figure else None}


# ---------------------------------------------------------------- figures and report

def fig_pair(x_real, fs_real, x_sim, fs_sim, fault_hz, fault, spec, path: Path) -> None:
    """Spectrum, squared envelope spectrum and 0.1 s of the waveform: real (left) and simulated
    (right)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    from bearing_sim.calibration import record_psd
    fig, ax = plt.subplots(3, 2, figsize=(11, 8), sharey='row')
    for col, (x, fs, who) in enumerate(((x_real, fs_real, 'real'), (x_sim, fs_sim, 'simulated'))):
        f, p = record_psd(x, fs)
        a = ax[0, col]
        a.semilogy(f / 1000, p, lw=0.6, color='k')
        a.set_xlim(0, min(fs / 2, 6000) / 1000)
        a.set_xlabel('frequency [kHz]')
        a.set_ylabel('PSD [(m/s$^2$)$^2$/Hz]')
        a.set_title(f'{who}: {spec["record"]} ({CHANNEL})', fontsize=9)
        fe, s = envelope_spectrum(x - x.mean(), fs, SES_BAND_HZ[0], min(SES_BAND_HZ[1], fs / 2))
        sel = (fe > 2) & (fe < 3.6 * fault_hz)
        a = ax[1, col]
        a.plot(fe[sel], s[sel], lw=0.6, color='k')
        for h in (1, 2, 3):
            a.axvline(h * fault_hz, color='tab:red', ls='--', lw=0.7,
                      label=f'{fault} harmonics' if h == 1 else None)
        a.set_yscale('log')
        a.set_xlabel('envelope frequency [Hz]')
        a.set_ylabel('SES [(m/s$^2$)$^2$]')
        a.legend(fontsize=7)
        n = int(0.1 * fs)
        a = ax[2, col]
        a.plot(np.arange(n) / fs * 1000, x[:n] / G, lw=0.6, color='k')
        a.set_xlabel('time [ms]')
        a.set_ylabel('acceleration [g]')
    for a in ax.ravel():
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _fmt(v, unit=''):
    if v is None:
        return '-'
    if isinstance(v, str):
        return v
    if 'share' in unit:
        return f'{100 * v:.1f} %'
    return f'{v:.4g}'


def _err(c):
    e = c['error']
    if e is None:
        return ''
    if c['unit'].endswith('dB'):
        return f'{e:+.1f} dB'
    return f'{100 * e:+.2f} %' if c['check'] == 'fault line' else f'{100 * e:+.0f} %'


def _tol(c):
    t = c['tolerance']
    if isinstance(t, str):
        return t
    if c['unit'].endswith('dB'):
        return f'+/-{t:g} dB'
    return f'+/-{100 * t:g} %'


def write_report(results: List[dict], reports: Path, meta: dict) -> None:
    """reports/match.json and reports/match.md."""
    n_ok = sum(r['within_tolerance'] for r in results)
    doc = {'meta': meta, 'tolerances': TOLERANCES, 'band_min_share': BAND_MIN_SHARE,
           'records': len(results), 'records_within_tolerance': n_ok, 'results': results}
    (reports / 'match.json').write_text(json.dumps(doc, indent=1, default=float) + '\n')
    md = ['# Real CWRU records against their simulated twins', '',
          'Written by `make match` (tools/match.py); what is compared and why the tolerances '
          f'are what they are: [docs/match.md](../docs/match.md). Rig `{meta["rig"]}`, drive-end '
          f'channel, seed {meta["seed"]}, {meta["date_utc"]}.', '',
          f'**{n_ok} of {len(results)} records within every tolerance.**', '',
          '| record | checks passed | misses |', '|---|---|---|']
    for r in results:
        miss = [f"{c['check']} ({_err(c) or c['simulated']})" for c in r['checks']
                if not c['pass']]
        md.append(f"| {r['record']} | {sum(c['pass'] for c in r['checks'])} of "
                  f"{len(r['checks'])} | {', '.join(miss) or '-'} |")
    md += ['', '## Before the path: the twin with a flat drive-end path', '',
           'The same twin with the drive-end path flat (no modes, bearing gain 1, no '
           'structure-borne or electrical noise): what the bearing model and its mount give at '
           'the housing.', '',
           '| record | RMS real / twin / flat [g] | kurtosis real / twin / flat '
           '| share 2.5-3.5 kHz real / twin / flat | share 3.5-4.5 kHz real / twin / flat |',
           '|---|---|---|---|---|']
    for r in results:
        a, b, c = r['real'], r['simulated'], r['simulated_flat_path']
        md.append(f"| {r['record']} | {a['rms_g']:.3f} / {b['rms_g']:.3f} / {c['rms_g']:.3f} | "
                  f"{a['kurtosis']:.1f} / {b['kurtosis']:.1f} / {c['kurtosis']:.1f} | "
                  + ' | '.join(f"{100 * a['band_share'][i]:.0f} / {100 * b['band_share'][i]:.0f} "
                               f"/ {100 * c['band_share'][i]:.0f} %" for i in (3, 4)) + ' |')
    md += ['', '## Resonances of the real records (peak picking, drive end, 0.5-5.4 kHz)', '',
           'Half-power damping on the 150 Hz running median of the PSD '
           '(`bearing_sim.calibration.pick_modes`); participation relative to the record\'s '
           'largest. Not used by the fit (that takes the healthy record only: '
           'docs/match.md).', '',
           '| record | resonances: frequency, damping, height, relative participation '
           '| median PSD 0.5-5.4 kHz |', '|---|---|---|']
    for r in results:
        res = '; '.join(f"{m['frequency_hz']:.0f} Hz, {m['damping']:.3f}, "
                        f"{m['height_db']:.0f} dB, {m['relative_participation']:.2f}"
                        for m in r['real_resonances'])
        md.append(f"| {r['record']} | {res} | {r['real_floor_psd']:.2g} (m/s^2)^2/Hz |")
    for r in results:
        s = r['spec']
        md += ['', f"## {r['record']}", '',
               f"{s['condition']}, {s['defect_size_in']:g} in"
               + (f", {s['defect_clock']} o'clock" if s['defect_clock'] else '')
               + f", {s['load_hp']} hp, {s['rpm']:.0f} rpm, {s['rate_hz'] / 1000:g} kHz, "
               f"{s['duration_s']:.2f} s; simulated in {r['simulation_wall_s']:g} s.", '',
               '| check | real | simulated | error | tolerance | pass |',
               '|---|---|---|---|---|---|']
        for c in r['checks']:
            md.append(f"| {c['check']} | {_fmt(c['real'], c['unit'])} | "
                      f"{_fmt(c['simulated'], c['unit'])} | "
                      f"{_err(c)} | {_tol(c)} | {'yes' if c['pass'] else '**no**'} |")
        if r['figure']:
            md += ['', f"![{r['record']}](figures/{r['figure']})"]
    (reports / 'match.md').write_text('\n'.join(md) + '\n')


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('records', nargs='*',
                    help='file stems of the records (all .mat files in --data when none)')
    ap.add_argument('--data', type=Path, default=DATA, help='folder of the real CWRU records')
    ap.add_argument('--reports', type=Path, default=ROOT / 'reports',
                    help='where match.md/.json go')
    ap.add_argument('--duration', type=float, default=None,
                    help='twin duration [s] (default: the real record\'s)')
    ap.add_argument('--seed', type=int, default=0, help='seed of the simulation')
    ap.add_argument('--rig', default=RIG,
                    help='rig name or rig file of the twins (default cwru_stand)')
    a = ap.parse_args(argv)
    files = sorted(a.data.glob('*.mat'))
    if a.records:
        files = [f for f in files if f.stem in a.records]
        missing = sorted(set(a.records) - {f.stem for f in files})
        if missing:
            print(f'match: no record {", ".join(missing)} in {a.data}', file=sys.stderr)
            return 2
    if not files:
        print(f'match: no .mat records in {a.data}; give --data DIR', file=sys.stderr)
        return 2
    figs = a.reports / 'figures'
    figs.mkdir(parents=True, exist_ok=True)
    results = []
    with tempfile.TemporaryDirectory(prefix='match_') as work:
        for f in files:
            fig = figs / f'match_{f.stem.replace("@", "_at_")}.png'
            r = match_record(f, Path(work), a.rig, a.seed, a.duration, fig)
            miss = [c['check'] for c in r['checks'] if not c['pass']]
            print(f"{f.stem}: {'within tolerance' if not miss else 'misses ' + ', '.join(miss)}")
            results.append(r)
    meta = {'seed': a.seed, 'rig': a.rig,
            'date_utc': time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime()),
            'data': os.path.relpath(a.data, ROOT), 'duration_s': a.duration}
    write_report(results, a.reports, meta)
    print(f"match: {sum(r['within_tolerance'] for r in results)} of {len(results)} records "
          f"within tolerance; {a.reports / 'match.md'}")
    return 0


if __name__ == '__main__':
    sys.exit(main())
