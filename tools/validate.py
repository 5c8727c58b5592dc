#!/usr/bin/env python3
"""Validate the multi-body bearing model against the seed (Leturiondo et al. 2016, Tables 2-3).

Writes reports/validation.json and reports/validation.md. Run: `make validate`.

- Table 2: damaged outer race (2 mm spall in the load zone), 100/200/400/600 rpm, 60 shaft
  turns each after a 0.5 s settling time: BPFO and 2xBPFO located in the amplitude spectrum
  of the vertical (load-direction) housing acceleration (Hann, 8x zero-padded, Gaussian
  sub-bin interpolation: bearing_diag.dsp.spectrum.refine_peak), vs seed Eq. 11.
- Table 3: 240 -> 400 rpm in 9.6 s: computed order tracking with the exact shaft angle
  (bearing_diag.dsp.order.resample_to_angle), order spectrum, BPOO and 2xBPOO.
- healthy vs damaged: level of the lines at k x BPFO (k = 1..3) above the local floor, on
  the model output plus the rig's broadband floor (structural noise and the PCB 356A17's
  electrical noise), in the spectrum and in the squared envelope spectrum (SES) of the
  housing-resonance band. A line stands out when it is above the level that the same
  measurement on the noise alone exceeds with probability FALSE_ALARM (Monte-Carlo).
- physical checks: static load sharing vs Stribeck, cage slip at each speed.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy.signal import butter, sosfiltfilt

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'tools'))
from srcpath import add_source_paths  # noqa: E402

add_source_paths()

from bearing_common.units import rpm_to_rad_s  # noqa: E402
from bearing_diag.dsp.envelope import envelope_spectrum  # noqa: E402
from bearing_diag.dsp.order import order_spectrum, resample_to_angle  # noqa: E402
from bearing_diag.dsp.spectrum import amplitude_spectrum, next_pow2, refine_peak  # noqa: E402
from bearing_sim.model import BearingModel, Defect, ModelConfig  # noqa: E402
from bearing_sim.model.load_sharing import ball_loads  # noqa: E402
from bearing_sim.model.run import simulate  # noqa: E402
from bearing_sim.rig.chain import RigConfig  # noqa: E402
from bearing_sim.rig.gearbox import Gearbox  # noqa: E402
from bearing_sim.rig.sensors import sensor_model  # noqa: E402

FS = 25600.0              # the triaxial accelerometer's rate
SETTLE_S = 0.5
SPEEDS_RPM = (100.0, 200.0, 400.0, 600.0)
TURNS = 60
RAMP = (240.0, 400.0, 9.6)
GOAL_PCT = 0.5
# A line "stands out" of the floor when it is above the level that the same line measurement
# on the rig's noise alone exceeds with probability FALSE_ALARM (per line): healthy passes
# when every k x BPFO line is below it, damaged when the 1x and 2x lines are above it. (A
# fixed 10 dB was used before: the noise alone exceeds it on 2-7 % of the lines, so a silent
# bearing would fail the 12 healthy lines 4 times in 10.)
FALSE_ALARM = 1e-3
NOISE_RECORDS = 10000     # Monte-Carlo records of the noise alone for the thresholds
MARGIN_DB = 20.0          # damaged SES lines >= 20 dB above the healthy ones
FLOOR_HALF_BINS = 60      # local floor: median of +-60 raw bins ...
FLOOR_EXCL_BINS = 4       # ... without the +-4 bins around the line
SEARCH_FRAC = 0.03        # peak search +-3 % around the theoretical line
PAD = 8


def line_level_db(freqs, spec, f_line, df_raw):
    """Level [dB] of the peak near f_line over the median floor around it."""
    fp, ap = refine_peak(freqs, spec, f_line, SEARCH_FRAC * f_line)
    df = freqs[1] - freqs[0]
    k = int(round(fp / df))
    step = max(1, int(round(df_raw / df)))
    idx = k + step * np.r_[np.arange(-FLOOR_HALF_BINS, -FLOOR_EXCL_BINS),
                           np.arange(FLOOR_EXCL_BINS + 1, FLOOR_HALF_BINS + 1)]
    idx = idx[(idx > 0) & (idx < len(spec))]
    floor = float(np.median(spec[idx]))
    return fp, ap, 20.0 * math.log10(max(ap, 1e-300) / max(floor, 1e-300))


def background_noise(n, speed_rad_s, seed):
    """Broadband floor the rig adds to the bearing: structural noise (bearing_sim.rig.chain
    defaults, scaled with speed^2 as there) plus the PCB 356A17's electrical noise."""
    rig = RigConfig()
    s = sensor_model('PCB_356A17')
    lo, hi = s.noise_band_hz
    sigma_sensor = s.noise_rms_m_s2 / math.sqrt(hi - lo) * math.sqrt(FS / 2.0)
    sigma_struct = rig.paths[0].structural_noise_m_s2 * (
        speed_rad_s / rig.reference_speed_rad_s) ** 2
    sigma = math.hypot(sigma_sensor, sigma_struct)
    return np.random.default_rng(seed).normal(0.0, sigma, n), sigma


def noise_line_thresholds_db(bpfo_order, lo_hz, hi_hz, records=NOISE_RECORDS,
                             false_alarm=FALSE_ALARM, seed=7, batch=25):
    """SES line levels [dB] (k = 1..3 x BPFO) that the rig's noise alone exceeds with
    probability ``false_alarm``, by Monte-Carlo over ``records`` white Gaussian records.

    The level of :func:`line_level_db` is a ratio of spectrum values, so it does not depend
    on the noise level; the search range (+-SEARCH_FRAC of the line) and the floor window
    hold the same number of bins at every speed for TURNS shaft turns, so one speed (600 rpm,
    the shortest record) gives the thresholds of all.
    """
    n_hz = 10.0
    n = int(round(TURNS / n_hz * FS))
    rng = np.random.default_rng(seed)
    levels = []
    for i in range(0, records, batch):
        x = rng.standard_normal((min(batch, records - i), n))
        fe, se = envelope_spectrum(x, FS, lo_hz, hi_hz)
        for row in se:
            levels.append([line_level_db(fe, row, h * bpfo_order * n_hz, fe[1] - fe[0])[2]
                           for h in (1, 2, 3)])
    return np.quantile(np.array(levels), 1.0 - false_alarm, axis=0)


def housing_band(cfg):
    b = cfg.bearing_data
    f_h = (math.sqrt(cfg.housing_stiffness_n_m / (b.outer_ring_mass_kg + cfg.housing_mass_kg))
           / (2 * math.pi))
    return 0.5 * f_h, min(4.0 * f_h, 0.4 * FS), f_h


def main() -> int:
    t_start = time.time()
    out = {'settings': {'fs_hz': FS, 'settle_s': SETTLE_S, 'turns': TURNS, 'window': 'hann',
                        'zero_padding': PAD, 'peak': 'bearing_diag.dsp.spectrum.refine_peak',
                        'goal_pct': GOAL_PCT, 'false_alarm_per_line': FALSE_ALARM,
                        'noise_records': NOISE_RECORDS,
                        'floor': f'median of +-{FLOOR_HALF_BINS} raw bins without '
                                 f'+-{FLOOR_EXCL_BINS}'},
           'table2': [], 'table2_envelope': [], 'table2_reduced': [], 'table3': [], 'healthy': [],
           'checks': {}}
    base = ModelConfig(output_rate_hz=FS)
    b = base.bearing_data
    orders = b.fault_orders()
    bpoo = orders['BPFO']
    lo_hz, hi_hz, f_h = housing_band(base)
    out['settings']['envelope_band_hz'] = [lo_hz, hi_hz]
    t0 = time.time()
    thr = noise_line_thresholds_db(bpoo, lo_hz, hi_hz)
    out['settings']['ses_threshold_db'] = [float(v) for v in thr]
    print(f'SES line thresholds (noise alone, p = {FALSE_ALARM:g} per line): '
          f'{"/".join(f"{v:.2f}" for v in thr)} dB ({time.time() - t0:.0f} s)', flush=True)
    noise_rms = None
    signals = {}
    for rpm in SPEEDS_RPM:
        w = rpm_to_rad_s(rpm)
        n_hz = rpm / 60.0
        dur = TURNS / n_hz
        for cond, defect in (('damaged', Defect(kind='outer_race')), ('healthy', None)):
            cfg = ModelConfig(output_rate_hz=FS, defect=defect)
            t0 = time.time()
            _, acc, st = simulate(cfg, [0.0, 1e6], [w, w], SETTLE_S + dur)
            wall = time.time() - t0
            i0 = int(round(SETTLE_S * FS))
            y = acc[i0:, 1]
            slip = float(np.mean(st['cage_slip'][i0:]))
            signals[(rpm, cond)] = (y, slip, wall, float(np.max(st['max_contact_force_n'][i0:])))
            print(f'{cond:8s} {rpm:5.0f} rpm: {dur:5.1f} s simulated in {wall:5.1f} s, '
                  f'cage slip {100 * slip:+.3f} %', flush=True)
        # Table 2 (noise-free model output)
        y, slip, wall, fmax = signals[(rpm, 'damaged')]
        n = len(y)
        f, s = amplitude_spectrum(y, FS, nfft=PAD * next_pow2(n))
        fe, se = envelope_spectrum(y, FS, lo_hz, hi_hz)
        se_f, se_s = fe, se
        for h in (1, 2):
            th = h * bpoo * n_hz
            fp, _ = refine_peak(f, s, th, SEARCH_FRAC * th)
            out['table2'].append({'speed_rpm': rpm, 'motor_rpm': rpm * Gearbox().first_stage_ratio,
                                  'harmonic': h, 'theory_hz': th, 'model_hz': fp,
                                  'error_pct': 100.0 * (fp - th) / th,
                                  'cage_slip_pct': 100.0 * slip})
            fpe, _ = refine_peak(se_f, se_s, th, SEARCH_FRAC * th)
            out['table2_envelope'].append({'speed_rpm': rpm, 'harmonic': h, 'theory_hz': th,
                                           'model_hz': fpe, 'error_pct': 100.0 * (fpe - th) / th})
        # the reduced mode (what the simulation node runs by default), same measurement
        rcfg = ModelConfig(output_rate_hz=FS, defect=Defect(kind='outer_race'), mode='reduced')
        _, racc, _ = simulate(rcfg, [0.0, 1e6], [w, w], SETTLE_S + dur, keep_states=False)
        yr = racc[int(round(SETTLE_S * FS)):, 1]
        fr_, sr_ = envelope_spectrum(yr, FS, lo_hz, hi_hz)
        for h in (1, 2):
            th = h * bpoo * n_hz
            fp, _ = refine_peak(fr_, sr_, th, SEARCH_FRAC * th)
            out['table2_reduced'].append({'speed_rpm': rpm, 'harmonic': h, 'theory_hz': th,
                                          'model_hz': fp, 'error_pct': 100.0 * (fp - th) / th,
                                          'cage_slip_pct': 100.0 * rcfg.cage_slip})
        # healthy vs damaged, with the accelerometer's noise
        for cond in ('healthy', 'damaged'):     # healthy first: the damaged row compares to it
            y, slip, wall, fmax = signals[(rpm, cond)]
            noise, noise_rms = background_noise(len(y), w, seed=int(rpm))
            yn = y + noise
            f_noise, s_noise = envelope_spectrum(noise, FS, lo_hz, hi_hz)
            f, s = amplitude_spectrum(yn, FS, nfft=PAD * next_pow2(len(yn)))
            fe, se = envelope_spectrum(yn, FS, lo_hz, hi_hz)
            df_raw = FS / len(yn)
            row = {'speed_rpm': rpm, 'condition': cond, 'cage_slip_pct': 100 * slip,
                   'max_contact_force_n': fmax, 'sim_wall_s': wall}
            for h in (1, 2, 3):
                th = h * bpoo * n_hz
                _, _, db = line_level_db(f, s, th, df_raw)
                _, _, dbe = line_level_db(fe, se, th, fe[1] - fe[0])
                _, _, db0 = line_level_db(*amplitude_spectrum(y, FS, nfft=PAD * next_pow2(len(y))),
                                          th, df_raw)
                row[f'spectrum_db_{h}x'] = db
                row[f'ses_db_{h}x'] = dbe
                row[f'noise_free_spectrum_db_{h}x'] = db0
                # the same line in the noise record alone: what the bearing adds is the difference
                row[f'ses_noise_alone_db_{h}x'] = line_level_db(f_noise, s_noise, th,
                                                                f_noise[1] - f_noise[0])[2]
            row['noise_rms_m_s2'] = noise_rms
            row['signal_rms_m_s2'] = float(np.std(y))
            if cond == 'healthy':
                row['pass'] = bool(all(row[f'ses_db_{h}x'] < thr[h - 1] for h in (1, 2, 3)))
            else:
                row['pass'] = bool(all(row[f'ses_db_{h}x'] > thr[h - 1] for h in (1, 2)))
                hrow = out['healthy'][-1]
                row['ses_margin_over_healthy_db'] = min(row[f'ses_db_{h}x'] - hrow[f'ses_db_{h}x']
                                                        for h in (1, 2, 3))
            out['healthy'].append(row)
    out['settings']['noise_rms_m_s2_at_600rpm'] = noise_rms
    # Table 3: ramp
    r0, r1, tr = RAMP
    kt = np.array([0.0, SETTLE_S, SETTLE_S + tr])
    kw = rpm_to_rad_s(np.array([r0, r0, r1]))
    for cond, defect in (('damaged', Defect(kind='outer_race')),):
        cfg = ModelConfig(output_rate_hz=FS, defect=defect)
        t0 = time.time()
        t, acc, st = simulate(cfg, kt, kw, SETTLE_S + tr)
        wall = time.time() - t0
        print(f'ramp {cond}: {tr} s simulated in {wall:.1f} s', flush=True)
        i0 = int(round(SETTLE_S * FS))
        y = acc[i0:, 1]
        sos = butter(8, 100.0, fs=FS, output='sos')
        y_lp = sosfiltfilt(sos, acc[:, 1])[i0:]
        # exact shaft angle of the piecewise-linear speed, on a dense grid
        tg = np.linspace(SETTLE_S, SETTLE_S + tr, 20001)
        wg = np.interp(tg, kt, kw)
        ang = np.concatenate([[0.0], np.cumsum(0.5 * (wg[1:] + wg[:-1]) * np.diff(tg))])
        xa, _ = resample_to_angle(y_lp, FS, SETTLE_S, tg, ang, 64)
        nrev = len(xa) / 64.0
        o, so = order_spectrum(xa, 64, nfft=PAD * next_pow2(len(xa)))
        for h in (1, 2):
            th = h * bpoo
            op, _ = refine_peak(o, so, th, SEARCH_FRAC * th)
            out['table3'].append({'harmonic': h, 'theory_order': th, 'model_order': op,
                                  'error_pct': 100.0 * (op - th) / th, 'revolutions': nrev})
    # physical checks
    f_tot = base.radial_load_n
    m = BearingModel(base)
    loads, _ = ball_loads(f_tot, m.k_total, b.num_elements)
    out['checks']['stribeck'] = {
        'radial_load_n': f_tot, 'max_ball_load_n': float(loads.max()),
        'ratio_qmax_z_over_fr': float(loads.max() * b.num_elements / f_tot),
        'stribeck_constant': 4.37}
    out['checks']['k_n_n_m15'] = {'inner': m.k_inner, 'outer': m.k_outer, 'ball_total': m.k_total}
    out['checks']['integration'] = {'step_s': m.dt_s, 'steps_per_output_sample': m.factor,
                                    'antialias_taps': len(m._dec.taps)}
    out['summary'] = {
        'table2_max_abs_error_pct': max(abs(r['error_pct']) for r in out['table2']),
        'table3_max_abs_error_pct': max(abs(r['error_pct']) for r in out['table3']),
        'table2_pass': all(abs(r['error_pct']) <= GOAL_PCT for r in out['table2']),
        'table3_pass': all(abs(r['error_pct']) <= GOAL_PCT for r in out['table3']),
        'healthy_pass': all(r['pass'] for r in out['healthy'] if r['condition'] == 'healthy'),
        'damaged_pass': all(r['pass'] for r in out['healthy'] if r['condition'] == 'damaged'),
        'min_ses_margin_db': min(r['ses_margin_over_healthy_db'] for r in out['healthy']
                                 if r['condition'] == 'damaged'),
        'margin_pass': all(r['ses_margin_over_healthy_db'] >= MARGIN_DB for r in out['healthy']
                           if r['condition'] == 'damaged'),
        'wall_s': time.time() - t_start}
    rep = ROOT / 'reports'
    rep.mkdir(exist_ok=True)
    (rep / 'validation.json').write_text(json.dumps(out, indent=2))
    (rep / 'validation.md').write_text(markdown(out))
    print(json.dumps(out['summary'], indent=2))
    return 0


def markdown(r) -> str:
    s = r['settings']
    thr = '/'.join(f'{v:.1f}' for v in s['ses_threshold_db'])
    L = ['# Model validation against the seed (Leturiondo et al. 2016)', '',
         f"Multi-body model, ER16K, {ModelConfig().radial_load_n:g} N radial load, output "
         f"{s['fs_hz']:g} Hz, {s['turns']} shaft turns after {s['settle_s']} s settling. "
         f"Peaks: Hann, {s['zero_padding']}x zero padding, {s['peak']}. Goal: |error| <= "
         f"{s['goal_pct']} % (seed: <= 1.6 % / 3.25 %).", '',
         '## Table 2: damaged outer race, spectrum of the vertical housing acceleration', '',
         '| shaft rpm (motor) | line | Eq. 11 [Hz] | model [Hz] | error [%] | cage slip [%] |',
         '|---|---|---|---|---|---|']
    for x in r['table2']:
        L.append(f"| {x['speed_rpm']:.0f} ({x['motor_rpm']:.0f}) | {x['harmonic']}xBPFO | "
                 f"{x['theory_hz']:.4f} | {x['model_hz']:.4f} | {x['error_pct']:+.3f} | "
                 f"{x['cage_slip_pct']:+.3f} |")
    L += ['', "Same lines in the squared envelope spectrum (band "
          f"{s['envelope_band_hz'][0]:.0f}-{s['envelope_band_hz'][1]:.0f} Hz, around the housing "
          "mode):", '',
          '| shaft rpm | line | Eq. 11 [Hz] | model [Hz] | error [%] |', '|---|---|---|---|---|']
    for x in r['table2_envelope']:
        L.append(f"| {x['speed_rpm']:.0f} | {x['harmonic']}xBPFO | {x['theory_hz']:.4f} | "
                 f"{x['model_hz']:.4f} | {x['error_pct']:+.3f} |")
    L += ['',
          "Reduced mode (massless balls, kinematic cage with the default 1 % slip; the "
          "simulation node's default), SES:", '',
          '| shaft rpm | line | Eq. 11 [Hz] | model [Hz] | error [%] | imposed cage slip [%] |',
          '|---|---|---|---|---|---|']
    for x in r['table2_reduced']:
        L.append(f"| {x['speed_rpm']:.0f} | {x['harmonic']}xBPFO | {x['theory_hz']:.4f} | "
                 f"{x['model_hz']:.4f} | {x['error_pct']:+.3f} | {x['cage_slip_pct']:.1f} |")
    L += ['', '## Table 3: ramp 240 -> 400 rpm in 9.6 s, order spectrum (computed order tracking)',
          '', '| line | theory [orders] | model [orders] | error [%] |', '|---|---|---|---|']
    for x in r['table3']:
        L.append(f"| {x['harmonic']}xBPOO | {x['theory_order']:.4f} | {x['model_order']:.4f} | "
                 f"{x['error_pct']:+.3f} |")
    L += ['', '## Healthy vs damaged: lines at k x BPFO over the local floor [dB]', '',
          "Model output plus the rig's broadband floor: structural noise of "
          "bearing_sim.rig.chain (0.3 m/s^2 rms at 600 rpm, scaled with speed^2) and the PCB "
          f"356A17's electrical noise (together {s['noise_rms_m_s2_at_600rpm']:.3g} m/s^2 rms at "
          f"600 rpm). Floor: {s['floor']}. Criteria, on the squared envelope spectrum (SES, band "
          f"{s['envelope_band_hz'][0]:.0f}-{s['envelope_band_hz'][1]:.0f} Hz): a line stands out "
          "when it is above the level that the same measurement on the noise alone exceeds with "
          f"probability {s['false_alarm_per_line']:g} ({s['noise_records']} Monte-Carlo noise "
          f"records: {thr} dB for k = 1/2/3). Healthy passes when every line k = 1..3 is below "
          "it; damaged passes when the lines at 1x and 2x are above it; and the damaged lines "
          f"must stand >= {MARGIN_DB:.0f} dB above the healthy ones. (The noise alone exceeds a "
          "fixed 10 dB on 2-7 % of the lines.) In the plain spectrum the lines k = 1..3 lie in "
          "the noise for both conditions (an outer-race spall's low harmonics are weak in "
          "acceleration; its comb is strong around the housing mode, which is what the SES "
          "demodulates). The noise-free column is the model alone: a healthy bearing still has "
          "a weak, perfectly periodic varying-compliance excitation at the ball-pass rate, "
          "which stands out of a noise-free floor and, after demodulation (SES), even of the "
          "rig noise.", '',
          '| rpm | condition | rms model / noise [m/s^2] | spectrum 1x/2x/3x | SES 1x/2x/3x '
          '| SES of the noise alone 1x/2x/3x | noise-free spectrum 1x/2x/3x | pass |',
          '|---|---|---|---|---|---|---|---|']
    for x in r['healthy']:
        def f3(p, x=x):
            return '/'.join(f"{x[f'{p}_{h}x']:.1f}" for h in (1, 2, 3))
        L.append(f"| {x['speed_rpm']:.0f} | {x['condition']} | "
                 f"{x['signal_rms_m_s2']:.2g} / {x['noise_rms_m_s2']:.2g} | "
                 f"{f3('spectrum_db')} | {f3('ses_db')} | {f3('ses_noise_alone_db')} | "
                 f"{f3('noise_free_spectrum_db')} | {'yes' if x['pass'] else 'NO'} |")
    c = r['checks']
    L += ['', '## Physical checks', '',
          "- Static load sharing (zero clearance): Q_max Z / F_r = "
          f"{c['stribeck']['ratio_qmax_z_over_fr']:.3f} (Stribeck: 4.37; 9 discrete balls with "
          "one at the bottom: 4.385).",
          f"- Hertz constants K_n [N/m^1.5]: inner {c['k_n_n_m15']['inner']:.4g}, outer "
          f"{c['k_n_n_m15']['outer']:.4g}, ball in series {c['k_n_n_m15']['ball_total']:.4g}.",
          f"- Integration step {c['integration']['step_s'] * 1e6:.3f} us "
          f"({c['integration']['steps_per_output_sample']} per output sample), anti-alias FIR "
          f"{c['integration']['antialias_taps']} taps.", '',
          '## Summary', '']
    sm = r['summary']
    L.append(f"- Table 2: max |error| {sm['table2_max_abs_error_pct']:.3f} % -> "
             f"{'goal met' if sm['table2_pass'] else 'GOAL NOT MET'} (<= {s['goal_pct']} %).")
    L.append(f"- Table 3: max |error| {sm['table3_max_abs_error_pct']:.3f} % -> "
             f"{'goal met' if sm['table3_pass'] else 'GOAL NOT MET'}.")
    L.append(f"- Damaged lines stand out (SES above {thr} dB): "
             f"{'met' if sm['damaged_pass'] else 'NOT MET'}.")
    L.append(f"- Healthy lines below {thr} dB in the SES: "
             f"{'met' if sm['healthy_pass'] else 'NOT MET'}.")
    L.append(f"- Damaged over healthy SES margin: min {sm['min_ses_margin_db']:.1f} dB "
             f"({'met' if sm['margin_pass'] else 'NOT MET'}, goal >= {MARGIN_DB:.0f} dB).")
    L.append(f"- Wall time {sm['wall_s']:.0f} s.")
    return '\n'.join(L) + '\n'


if __name__ == '__main__':
    sys.exit(main())
