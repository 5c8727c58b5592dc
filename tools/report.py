"""The demo report: built only from the bags that `make demo` recorded.

Every number in reports/demo.md comes from the messages the nodes published in this run
(read back from the bags), from the bearing catalog (theory, seed Eq. 11), or from the
seed's text (its experimental values, quoted as such).
"""

from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path
from typing import Dict, List

import numpy as np

from bearing_bag.reader import BagReader
from bearing_common.catalog import load_bearing
from bearing_common.node import import_message_type
from bearing_diag.dsp.spectrum import refine_peak
from bearing_sim.rig.gearbox import Gearbox

TABLE = '/table'
# The seed's experimental values that survive in its text (shared/docs/domain.md), by shaft rpm.
SEED_EXPERIMENT = {(100, 1): 5.93, (400, 2): 48.5, (600, 1): 36.2, (600, 2): 72.0}
SEED_MODEL = {(100, 1): 5.86}
SEED_TABLE3_THEORY = {1: 3.57, 2: 7.14}


def _t(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def read_bag(path: Path, topics: List[str]) -> Dict[str, list]:
    """Deserialized messages of ``topics`` (those present), in log order."""
    from rclpy.serialization import deserialize_message
    r = BagReader(path)
    present = [t for t in topics if t in r.topics]
    out: Dict[str, list] = defaultdict(list)
    classes = {}
    for m in r.messages(topics=present):
        cls = classes.get(m.type) or classes.setdefault(m.type, import_message_type(m.type))
        out[m.topic].append(deserialize_message(m.data, cls))
    return out


def _axis(msg) -> np.ndarray:
    return msg.axis_start + msg.axis_resolution * np.arange(len(msg.values))


def _last(msgs, sensor: str, channel: str):
    sel = [m for m in msgs if m.sensor_id == sensor and m.channel_name == channel]
    return sel[-1] if sel else None


def alarm_intervals(dets, fault: str) -> List[tuple]:
    """(rose_s, cleared_s or None) of a fault, over all channels (any channel alarmed)."""
    by_t = defaultdict(bool)
    for d in dets:
        if d.fault_type == fault:
            by_t[_t(d.header.stamp)] |= bool(d.detected)
    out, start = [], None
    for t in sorted(by_t):
        if by_t[t] and start is None:
            start = t
        elif not by_t[t] and start is not None:
            out.append((start, t))
            start = None
    if start is not None:
        out.append((start, None))
    return out


class ScenarioResult:
    """What the report needs of one scenario's bag."""

    TOPICS = ['/fault_detection', f'{TABLE}/fault_detection', f'{TABLE}/envelope_spectrum',
              f'{TABLE}/spectrum', f'{TABLE}/order_spectrum', f'{TABLE}/envelope_order_spectrum',
              '/envelope_order_spectrum', '/bearing_health']

    def __init__(self, sc, bag: Path, sensor='uniaxial', channel='uniaxial_a'):
        self.sc, self.bag, self.sensor, self.channel = sc, bag, sensor, channel
        self.msgs = read_bag(bag, self.TOPICS)
        self.rolling = self.msgs['/fault_detection']
        self.table_dets = [d for d in self.msgs[f'{TABLE}/fault_detection']
                           if d.sensor_id == sensor and d.channel_name == channel]
        self.ses = _last(self.msgs[f'{TABLE}/envelope_spectrum'], sensor, channel)
        self.spec = _last(self.msgs[f'{TABLE}/spectrum'], sensor, channel)
        self.order = _last(self.msgs[f'{TABLE}/order_spectrum'], sensor, channel)
        self.env_order = _last(self.msgs[f'{TABLE}/envelope_order_spectrum'], sensor, channel)

    def last_table_detection(self, fault: str):
        sel = [d for d in self.table_dets if d.fault_type == fault]
        return sel[-1] if sel else None


def table2_rows(results: Dict[str, ScenarioResult], bearing, gearbox: Gearbox) -> List[dict]:
    rows = []
    for r in results.values():
        sc = r.sc
        if sc.shaft_rpm is None or sc.condition == 'healthy' or r.ses is None:
            continue
        shaft_hz = sc.shaft_rpm / 60.0
        theory = bearing.fault_frequencies_hz(shaft_hz)['BPFO']
        det = r.last_table_detection('BPFO')
        f = _axis(r.ses)
        vals = np.asarray(r.ses.values, dtype=np.float64)
        # Fundamental: the node's own measurement; 2x: the node's published SES, refined
        # below one bin around twice it (search +/- 2 bins).
        f1 = det.measured_hz if det is not None and det.measured_hz > 0 else \
            refine_peak(f, vals, theory, 0.03 * theory)[0]
        f2 = refine_peak(f, vals, 2 * f1, 2 * r.ses.axis_resolution)[0]
        for h, fm in ((1, f1), (2, f2)):
            th = h * theory
            row = {'speed_rpm': sc.shaft_rpm,
                   'motor_rpm': sc.shaft_rpm * gearbox.first_stage_ratio, 'harmonic': h,
                   'theory_hz': round(th, 4), 'model_hz': round(float(fm), 4),
                   'error_pct': round(100 * (fm - th) / th, 3),
                   'resolution_hz': round(r.ses.axis_resolution, 4),
                   'window_s': round(r.ses.window_duration_s, 3),
                   'detected': bool(det.detected) if det is not None else False,
                   'snr_db': round(float(det.snr_db), 1) if det is not None else None}
            exp = SEED_EXPERIMENT.get((int(sc.shaft_rpm), h))
            if exp is not None:
                row['seed_experiment_hz'] = exp
                row['vs_seed_experiment_pct'] = round(100 * (fm - exp) / exp, 2)
            if (int(sc.shaft_rpm), h) in SEED_MODEL:
                row['seed_model_hz'] = SEED_MODEL[(int(sc.shaft_rpm), h)]
            rows.append(row)
    return rows


def healthy_rows(results: Dict[str, ScenarioResult]) -> List[dict]:
    rows = []
    for name, r in results.items():
        det = r.last_table_detection('BPFO')
        alarms = alarm_intervals(r.rolling, 'BPFO')
        windows = len({_t(d.header.stamp) for d in r.rolling if d.fault_type == 'BPFO'})
        alarmed = len(
            {_t(d.header.stamp) for d in r.rolling if d.fault_type == 'BPFO' and d.detected})
        rows.append({'scenario': name, 'condition': r.sc.condition,
                     'table_bpfo_detected': bool(det.detected) if det else False,
                     'table_bpfo_snr_db': round(float(det.snr_db), 1) if det else None,
                     'rolling_windows': windows, 'rolling_windows_bpfo_alarm': alarmed,
                     'first_bpfo_alarm_s': round(alarms[0][0], 2) if alarms else None,
                     'other_alarms': sorted({d.fault_type for d in r.rolling
                                             if d.detected and d.fault_type != 'BPFO'})})
    return rows


def table3_rows(results: Dict[str, ScenarioResult], bearing) -> List[dict]:
    rows = []
    for r in results.values():
        if r.sc.ramp_rpm is None or r.sc.condition == 'healthy' or r.env_order is None:
            continue
        # The node's envelope order spectrum: the raw order spectrum of the housing is
        # dominated by the shafts' and gears' orders (see the figure), BPOO stands out after
        # demodulation.
        o = _axis(r.env_order)
        vals = np.asarray(r.env_order.values, dtype=np.float64)
        theory = bearing.fault_orders()['BPFO']
        o1 = refine_peak(o, vals, theory, 0.03 * theory)[0]
        o2 = refine_peak(o, vals, 2 * o1, 2 * r.order.axis_resolution)[0]
        for h, om in ((1, o1), (2, o2)):
            th = h * theory
            rows.append({'harmonic': h, 'theory_order': round(th, 4),
                         'model_order': round(float(om), 4),
                         'error_pct': round(100 * (om - th) / th, 3),
                         'seed_theory_order': SEED_TABLE3_THEORY[h],
                         'resolution_orders': round(r.env_order.axis_resolution, 4)})
    return rows


# ---------------------------------------------------------------- figures

def _plt():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def _mark(ax, xs, color, label, style='--'):
    for i, x in enumerate(xs):
        ax.axvline(x, color=color, ls=style, lw=0.8, alpha=0.8, label=label if i == 0 else None)


def fig_spectra(pair, bearing, gearbox: Gearbox, path: Path, kind: str) -> None:
    """Healthy vs damaged (seed Figs. 2-5): amplitude spectrum or SES with lines marked."""
    plt = _plt()
    rpm = pair[0].sc.shaft_rpm
    shaft_hz = rpm / 60.0
    bpfo = bearing.fault_frequencies_hz(shaft_hz)['BPFO']
    fmax = 6.5 * bpfo if kind == 'envelope' else 12 * bpfo
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for ax, r in zip(axes, pair):
        msg = r.ses if kind == 'envelope' else r.spec
        if msg is None:
            continue
        f = _axis(msg)
        v = np.asarray(msg.values)
        sel = (f > 2 * msg.axis_resolution) & (f <= fmax)      # leave out the DC bins
        ax.plot(f[sel], v[sel], lw=0.7, color='k')
        _mark(ax, [k * bpfo for k in range(1, 7) if k * bpfo < fmax], 'tab:red', 'BPFO harmonics')
        so = gearbox.shaft_orders()
        for shaft, color in (('input', 'tab:green'), ('intermediate', 'tab:blue'),
                             ('output', 'tab:purple')):
            fs = so[shaft] * shaft_hz
            _mark(ax, [k * fs for k in range(1, 4) if k * fs < fmax], color, f'{shaft} shaft 1-3x',
                  ':')
        mesh = [m * shaft_hz for m in gearbox.mesh_orders() if m * shaft_hz < fmax]
        _mark(ax, mesh, 'tab:brown', 'gear mesh', '-.')
        unit = '(m/s$^2$)$^2$' if kind == 'envelope' else 'm/s$^2$'
        ax.set_ylabel(f'{r.sc.condition}\n[{unit}]')
        ax.set_yscale('log')
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc='upper right')
    axes[-1].set_xlabel('frequency [Hz]')
    title = 'Squared envelope spectrum' if kind == 'envelope' else 'Acceleration spectrum'
    window = next(
        (f', window {m.window_duration_s:.2f} s' for m in (r.ses for r in pair) if m is not None),
        '')
    motor_rpm = gearbox.first_stage_ratio * rpm
    fig.suptitle(f'{title}, shaft {rpm:.0f} rpm (motor {motor_rpm:.0f} rpm), sensor '
                 f'{pair[0].sensor}/{pair[0].channel}{window}')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def fig_ramp(pair, bearing, path_orders: Path, path_map: Path) -> None:
    """Seed Fig. 6: order spectra of the ramp (raw and envelope), and an rpm-order map."""
    plt = _plt()
    bpoo = bearing.fault_orders()['BPFO']
    fig, axes = plt.subplots(2, 2, figsize=(11, 5.5), sharex=True)
    for row, r in zip(axes, pair):
        for ax, msg, unit, what in ((row[0], r.order, 'm/s$^2$', 'order spectrum'),
                                    (row[1], r.env_order, '(m/s$^2$)$^2$',
                                     'envelope order spectrum')):
            if msg is None:
                continue
            o = _axis(msg)
            v = np.asarray(msg.values)
            sel = (o > 2 * msg.axis_resolution) & (o <= 12)    # leave out the DC bins
            ax.plot(o[sel], v[sel], lw=0.7, color='k')
            _mark(ax, [k * bpoo for k in (1, 2, 3)], 'tab:red', 'BPOO harmonics')
            _mark(ax, [1, 2, 3], 'tab:blue', 'shaft orders', ':')
            ax.set_yscale('log')
            ax.set_ylabel(f'{r.sc.condition}\n[{unit}]')
            ax.set_title(what, fontsize=9)
            ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel('order [cycles / shaft revolution]')
    fig.suptitle('The 240 -> 400 rpm ramp in the order domain (seed Fig. 6), long-window node, '
                 f'{pair[0].sensor}/{pair[0].channel}')
    fig.tight_layout()
    fig.savefig(path_orders, dpi=110)
    plt.close(fig)
    # rpm-order map from the rolling diagnostic node's envelope order spectra (damaged run)
    dmg = pair[-1]
    msgs = [m for m in dmg.msgs['/envelope_order_spectrum']
            if m.sensor_id == dmg.sensor and m.channel_name == dmg.channel]
    if not msgs:
        return
    grid = np.linspace(0, 12, 600)
    rows, rpms = [], []
    for m in msgs:
        rows.append(np.interp(grid, _axis(m), np.asarray(m.values), right=np.nan))
        rpms.append(m.shaft_speed_rad_s * 60 / (2 * math.pi))
    img = 10 * np.log10(np.maximum(np.array(rows), 1e-12))
    fig, ax = plt.subplots(figsize=(9, 4.5))
    pc = ax.pcolormesh(grid, np.array(rpms), img, shading='nearest', cmap='magma',
                       vmin=np.nanpercentile(img, 5), vmax=np.nanmax(img))
    for k in (1, 2, 3):
        ax.axvline(k * bpoo, color='c', ls='--', lw=0.7)
    ax.set_xlabel('order')
    ax.set_ylabel('shaft speed [rpm]')
    fig.colorbar(pc, label='dB re 1 (m/s$^2$)$^2$')
    ax.set_title('Damaged ramp: rolling envelope order spectra (BPOO harmonics dashed)')
    fig.tight_layout()
    fig.savefig(path_map, dpi=110)
    plt.close(fig)


def fig_timeline(results: Dict[str, ScenarioResult], path: Path) -> None:
    plt = _plt()
    names = list(results)
    fig, ax = plt.subplots(figsize=(9, 0.45 * len(names) + 1.2))
    colors = {'BPFO': 'tab:red', 'BPFI': 'tab:orange', 'BSF': 'tab:olive', 'FTF': 'tab:cyan'}
    for y, name in enumerate(names):
        r = results[name]
        ax.plot([0, r.sc.duration_s], [y, y], color='0.85', lw=6, solid_capstyle='butt')
        for k, fault in enumerate(('BPFO', 'BPFI', 'BSF', 'FTF')):
            for a, b in alarm_intervals(r.rolling, fault):
                ax.plot([a, b if b is not None else r.sc.duration_s], [y + 0.12 * k - 0.18] * 2,
                        color=colors[fault], lw=3, solid_capstyle='butt')
    for f, c in colors.items():
        ax.plot([], [], color=c, lw=3, label=f'{f} alarm')
    ax.set_yticks(range(len(names)), names)
    ax.set_xlabel('simulated time [s] (window start)')
    ax.legend(fontsize=7, ncol=4, loc='upper right')
    ax.set_title('Detection timeline of the diagnostic node (1 s windows)')
    ax.grid(axis='x', alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def fig_real(msgs, bearing, shaft_hz, path: Path, channel='drive_end') -> None:
    plt = _plt()
    ses = [m for m in msgs if m.channel_name == channel]
    if not ses:
        return
    m = ses[-1]
    f, v = _axis(m), np.asarray(m.values)
    ff = bearing.fault_frequencies_hz(shaft_hz)
    sel = (f > 2 * m.axis_resolution) & (f < 5.5 * ff['BPFO'])
    fig, ax = plt.subplots(figsize=(9, 3.5))
    ax.plot(f[sel], v[sel], lw=0.7, color='k')
    _mark(ax, [k * ff['BPFO'] for k in range(1, 6)], 'tab:red', 'BPFO harmonics')
    _mark(ax, [k * ff['BPFI'] for k in range(1, 4)], 'tab:orange', 'BPFI harmonics', ':')
    ax.set_yscale('log')
    ax.set_xlabel('frequency [Hz]')
    ax.set_ylabel('SES [(m/s$^2$)$^2$]')
    ax.legend(fontsize=7)
    ax.set_title(f'Real recording, replayed: CWRU OR007@6 0 hp, {channel}, band '
                 f'{m.band_low_hz:.0f}-{m.band_high_hz:.0f} Hz')
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ---------------------------------------------------------------- markdown

def _md_table(rows: List[dict], cols: List[tuple]) -> str:
    head = '| ' + ' | '.join(c[1] for c in cols) + ' |'
    sep = '|' + '|'.join('---' for _ in cols) + '|'
    body = []
    for r in rows:
        cells = []
        for key, _ in cols:
            v = r.get(key)
            cells.append('' if v is None else (f'{v:+.2f} %' if key.endswith('_pct') else str(v)))
        body.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join([head, sep, *body])


def build(runs, replay_bag: Path, real_bag: Path, out: Path, model_mode: str, quick: bool) -> dict:
    bearing = load_bearing('ER16K')
    gearbox = Gearbox()
    figs = out / 'figures'
    figs.mkdir(parents=True, exist_ok=True)
    results = {sc.name: ScenarioResult(sc, bag) for sc, bag in runs}

    t2, t3, health = (table2_rows(results, bearing, gearbox), table3_rows(results, bearing),
                      healthy_rows(results))
    by_speed = defaultdict(list)
    for r in results.values():
        key = r.sc.shaft_rpm if r.sc.shaft_rpm is not None else 'ramp'
        by_speed[key].append(r)
    figures = []
    for key, pair in by_speed.items():
        pair = sorted(pair, key=lambda r: r.sc.condition != 'healthy')
        if key == 'ramp':
            fig_ramp(pair, bearing, figs / 'ramp_order_spectrum.png',
                     figs / 'ramp_rpm_order_map.png')
            figures += ['ramp_order_spectrum.png', 'ramp_rpm_order_map.png']
        else:
            for kind in ('spectrum', 'envelope'):
                name = f'{kind}_{int(key)}rpm.png'
                fig_spectra(pair, bearing, gearbox, figs / name, kind)
                figures.append(name)
    fig_timeline(results, figs / 'detection_timeline.png')
    figures.append('detection_timeline.png')

    # real data
    cwru = load_bearing('SKF_6205_2RS')
    real = read_bag(replay_bag, ['/fault_detection', '/envelope_spectrum'])
    src = read_bag(real_bag, ['/shaft_state'])
    shaft_hz = src['/shaft_state'][0].speed_rad_s / (2 * math.pi) if src['/shaft_state'] else 0.0
    fig_real(real['/envelope_spectrum'], cwru, shaft_hz, figs / 'real_cwru_or007.png')
    figures.append('real_cwru_or007.png')
    real_rows = []
    for fault in ('BPFO', 'BPFI', 'BSF', 'FTF'):
        ds = [d for d in real['/fault_detection'] if d.fault_type == fault]
        alarmed = [d for d in ds if d.detected]
        best = max(ds, key=lambda d: d.snr_db) if ds else None
        real_rows.append({'fault': fault, 'windows': len({_t(d.header.stamp) for d in ds}),
                          'alarm_windows': len({_t(d.header.stamp) for d in alarmed}),
                          'expected_hz': round(best.expected_hz, 2) if best else None,
                          'measured_hz': (round(best.measured_hz, 2)
                                          if best and best.measured_hz else None),
                          'best_snr_db': round(float(best.snr_db), 1) if best else None})

    summary = {'model_mode': model_mode, 'quick': quick, 'table2': t2, 'table3': t3,
               'health': health,
               'real_data': {'bag': str(real_bag), 'shaft_hz': shaft_hz, 'faults': real_rows},
               'figures': figures, 'bags': {n: str(r.bag) for n, r in results.items()}}
    _write_md(out / 'demo.md', summary, results)
    return summary


def _write_md(path: Path, s: dict, results) -> None:
    L = ['# The seed\'s experiment on the node suite', '',
         f'Written by `make demo`{" --quick" if s["quick"] else ""} from the bags it recorded; '
         f'bearing model `{s["model_mode"]}` (docs/model.md). Monitored bearing ER16K on the '
         'intermediate shaft; damage: 2 mm outer-race spall. "Model" values were measured by '
         'the diagnostic node (`table/diagnostic`, one long window per test, sensor uniaxial_a) '
         'from the published accelerometer stream: the fundamental is the node\'s own '
         '`FaultDetection.measured_hz`, 2x is the sub-bin peak of the node\'s published squared '
         'envelope spectrum. Theory: seed Eq. 11 with the catalog geometry. Seed values: the '
         'experiment of Leturiondo et al. 2016, Table 2, where its text keeps them.', '',
         '## Table 2: BPFO and 2xBPFO at constant speed', '',
         _md_table(s['table2'], [('speed_rpm', 'shaft rpm'), ('motor_rpm', 'motor rpm'),
                                 ('harmonic', 'harmonic'),
                                 ('model_hz', 'model [Hz]'), ('theory_hz', 'theory [Hz]'),
                                 ('error_pct', 'model vs theory'),
                                 ('seed_experiment_hz', 'seed experiment [Hz]'),
                                 ('vs_seed_experiment_pct', 'model vs seed experiment'),
                                 ('seed_model_hz', "seed's model [Hz]"),
                                 ('resolution_hz', 'bin [Hz]'), ('snr_db', 'SNR [dB]')]), '']
    if s['table2']:
        worst = max(abs(r['error_pct']) for r in s['table2'])
        L += [f'Largest difference to theory: {worst:.2f} % (the seed\'s model: up to 1.59 %).',
              '']
    L += ['## Table 3: orders of the 240 -> 400 rpm ramp', '',
          _md_table(s['table3'], [('harmonic', 'harmonic'), ('model_order', 'model [orders]'),
                                  ('theory_order', 'theory [orders]'),
                                  ('error_pct', 'model vs theory'),
                                  ('seed_theory_order', "seed's theory"),
                                  ('resolution_orders', 'bin [orders]')]),
          '',
          'The seed\'s model agreed with its experiment within 2 % and with theory within 3.25 %.',
          '', '## Healthy vs damaged: does the diagnostic node tell them apart?', '',
          'Rolling detection: the node with its defaults (1 s windows, 3 consecutive windows of '
          'evidence). Long window: the table instance.', '',
          _md_table(s['health'], [('scenario', 'scenario'), ('condition', 'condition'),
                                  ('table_bpfo_detected', 'BPFO (long window)'),
                                  ('table_bpfo_snr_db', 'SNR [dB]'),
                                  ('rolling_windows', 'windows'),
                                  ('rolling_windows_bpfo_alarm', 'windows with BPFO alarm'),
                                  ('first_bpfo_alarm_s', 'first alarm [s]'),
                                  ('other_alarms', 'other alarms')]),
          '', '![timeline](figures/detection_timeline.png)', '', '## Spectra (seed Figs. 2-6)', '']
    for f in s['figures']:
        if f.startswith(('spectrum_', 'envelope_', 'ramp_')):
            L += [f'![{f}](figures/{f})', '']
    L += ['## Real data: CWRU OR007@6, 0 hp, replayed through the same node', '',
          f'Bag `{s["real_data"]["bag"]}` played by `player` with /clock; shaft '
          f'{60 * s["real_data"]["shaft_hz"]:.0f} rpm from the bag\'s `shaft_state`; bearing '
          'SKF_6205_2RS.', '',
          _md_table(s['real_data']['faults'], [('fault', 'fault'), ('windows', 'windows'),
                                               ('alarm_windows', 'alarm windows'),
                                               ('expected_hz', 'expected [Hz]'),
                                               ('measured_hz', 'measured [Hz]'),
                                               ('best_snr_db', 'best SNR [dB]')]),
          '', '![real](figures/real_cwru_or007.png)', '', '## Bags', '']
    for n, b in s['bags'].items():
        L.append(f'- `{n}`: `{b}`')
    path.write_text('\n'.join(L) + '\n')
