#!/usr/bin/env python3
"""The README's "Measured" table, generated from reports/*.json (run by `make bench`).

Every figure of the table is read from reports/bench.json (``make bench``),
reports/validation.json (``make validate``), reports/demo.json (``make demo``),
reports/match.json (``make match``) or reports/sim2real.json (``make sim2real``, also
written by ``make bench``), so it
exists once; the README holds only this generated copy, between the markers
``<!-- measured:begin -->`` and ``<!-- measured:end -->``. A benchmark key that the latest
bench run did not refresh is shown with *stale* and its date; a key that is missing is
shown as "not measured".

Usage: python tools/measured_table.py [--check] [--readme PATH] [--reports DIR]
(``--check``: exit 1 if the README's table differs from the generated one)
"""
import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BEGIN, END = '<!-- measured:begin -->', '<!-- measured:end -->'


class Reports:
    """The report files, and which bench keys a row used."""

    def __init__(self, reports: Path):
        def load(name):
            p = Path(reports) / name
            return json.loads(p.read_text()) if p.exists() else {}
        self.bench, self.validation, self.demo = (load('bench.json'), load('validation.json'),
                                                  load('demo.json'))
        self.match = load('match.json')
        self.sim2real = load('sim2real.json')
        self.runs = self.bench.get('_runs', {})

    def value(self, key):
        return self.bench.get(key)

    def fig(self, key, unit='', fmt='{:g}'):
        """One bench figure with its unit: the value, or the range min-max of one run's repeats."""
        v = self.bench.get(key)
        if v is None:
            return 'not measured'
        r = self.runs.get(key, {})
        if r.get('n', 1) > 1 and 'min' in r and r['min'] != r['max']:
            return f"{fmt.format(r['min'])}-{fmt.format(r['max'])}{unit}"
        return (fmt.format(v) if isinstance(v, (int, float)) else str(v)) + unit

    def per_yardstick(self, key) -> str:
        """' (N x the reference integrator)': a speed as a ratio to the run's own yardstick, the
        figure that carries from one machine to the next."""
        v, y = self.bench.get(key), self.bench.get('sim_multibody_reference_rtf')
        if not isinstance(v, (int, float)) or not isinstance(y, (int, float)) or y <= 0:
            return ''
        return f' ({v / y:.2f}x the reference)'

    def stale(self, keys):
        """'' or ' *(stale, DATE)*' when a bench key of the row was not refreshed by the latest run
        (or was written before tools/bench.py recorded the module of each key: unknown
        freshness)."""
        old = [self.runs[k].get('date_utc', '')[:10] for k in keys
               if k in self.runs and (self.runs[k].get('stale') or 'module' not in self.runs[k])]
        return f" *(stale, {min(old)})*" if old else ''


def _pct(x):
    return f'{x:+.2f} %'


def rows(r: Reports) -> list:
    """(what, measured, goal, detail link) per row."""
    out = []
    v = r.validation
    if v:
        t2 = max(abs(e['error_pct']) for e in v['table2'])
        t3 = max(abs(e['error_pct']) for e in v['table3'])
        out.append(('Seed Table 2: BPFO, 2xBPFO vs Eq. 11, 100-600 rpm (max error)', _pct(t2),
                    '<= 0.5 % (seed 1.6 %)', '[validation](reports/validation.md)'))
        out.append(('Seed Table 3: BPOO on the 240 -> 400 rpm ramp (max error)', _pct(t3),
                    '<= 0.5 % (seed 3.25 %)', '[validation](reports/validation.md)'))
        out.append(('Damaged SES lines over the healthy threshold (min margin)',
                    f"{v['summary']['min_ses_margin_db']:.1f} dB", '> 0 dB',
                    '[validation](reports/validation.md)'))
    d = r.demo
    if d and d.get('health'):
        h = d['health']
        miss = [x['scenario'] for x in h if (x['condition'] == 'healthy') == bool(
            x['table_bpfo_detected'])]
        out.append(('`make demo`: BPFO verdicts of the node on the seed matrix',
                    f"{len(h) - len(miss)} of {len(h)} right", 'all', '[demo](reports/demo.md)'))

    m = r.match
    if m and m.get('results'):
        checks = [c for x in m['results'] for c in x['checks']]
        out.append(('`make match`: real CWRU records whose simulated twin is within every '
                    'tolerance',
                    f"{m['records_within_tolerance']} of {m['records']} "
                    f"({sum(c['pass'] for c in checks)} of {len(checks)} checks)",
                    'all', '[match](reports/match.md)'))

    def bench(what, keys, text, goal, link):
        out.append((what, text + r.stale(keys), goal, link))

    bench('Multibody model, fast integrator (`sim_multibody_rtf`, 25.6 kHz)',
          ['sim_multibody_rtf'],
          r.fig('sim_multibody_rtf', 'x real time') + r.per_yardstick('sim_multibody_rtf'),
          '>= 10x (>= 6x the reference)', '[model](docs/model.md#performance)')
    bench('Reduced model (`sim_reduced_rtf`)', ['sim_reduced_rtf'],
          r.fig('sim_reduced_rtf', 'x real time') + r.per_yardstick('sim_reduced_rtf'),
          '>= 50x', '[model](docs/model.md#performance)')
    bench('Peak memory while a model runs (multibody / reduced)',
          ['sim_peak_rss_mb', 'sim_reduced_peak_rss_mb'],
          f"{r.fig('sim_peak_rss_mb', ' MB')} / {r.fig('sim_reduced_peak_rss_mb', ' MB')}", '',
          '[model](docs/model.md#performance)')
    bench('Rig stream, /clock mode, multibody (reduced)',
          ['rig_stream_rtf_multibody', 'rig_stream_rtf'],
          f"{r.fig('rig_stream_rtf_multibody', 'x')}{r.per_yardstick('rig_stream_rtf_multibody')} "
          f"({r.fig('rig_stream_rtf', 'x')})", '>= 6x (>= 2x)',
          '[rig](docs/rig.md#performance)')
    # the model timed right before and after the rig run (bench_rig), and, as the issue first
    # defined it, over the model's keys of bench_model, measured minutes earlier in the run
    adjacent_keys = ['rig_chain_ratio_multibody', 'rig_chain_ratio_reduced']
    chain_keys = ['rig_stream_rtf_multibody', 'sim_multibody_rtf', 'rig_stream_rtf',
                  'sim_reduced_rtf']
    adj_mb, adj_red = (r.bench.get(k) for k in adjacent_keys)
    rig_mb, sim_mb, rig_red, sim_red = (r.bench.get(k) for k in chain_keys)
    across = (f'{rig_mb / sim_mb:.2f} ({rig_red / sim_red:.2f})'
              if all(isinstance(x, (int, float)) and x > 0
                     for x in (rig_mb, sim_mb, rig_red, sim_red)) else 'not measured')
    if all(isinstance(x, (int, float)) for x in (adj_mb, adj_red)):
        chain_fig = (f"{r.fig('rig_chain_ratio_multibody', fmt='{:.2f}')} "
                     f"({r.fig('rig_chain_ratio_reduced', fmt='{:.2f}')}), the model timed right "
                     f"before and after the rig; over bench_model's keys, minutes apart: {across}")
        keys = adjacent_keys + chain_keys
    else:
        chain_fig, keys = across, chain_keys
    bench('Rig chain: the rig stream over its model alone, multibody (reduced)', keys, chain_fig,
          '>= 0.85 (>= 0.5)', '[rig](docs/rig.md#performance)')
    late = r.value('rig_late_blocks')
    bench('Real-time rig soak: late / lost blocks', ['rig_late_blocks'],
          f"{late['late']} / {late['lost']} of {late['blocks']} in {late['soak_s']:g} s" if late
          else 'not measured',
          '0 / 0', '[rig](docs/rig.md#performance)')
    slow = r.value('rig_late_blocks_slow')
    bench('Slow-machine stand-in (issue #23\'s machine: two cores, each beside a busy loop that '
          'slows the reference integrator to <= 1.5x): one default rig late / lost; two '
          'multibody rigs, worst late fraction',
          ['rig_late_blocks_slow', 'fleet_late_fraction_slow_multibody',
           'rig_slow_standin_reference_rtf', 'rig_slow_standin_reference_rtf_after'],
          (f"{slow['late']} / {slow['lost']} of {slow['blocks']} in {slow['soak_s']:g} s; "
           f"{r.fig('fleet_late_fraction_slow_multibody')} (reference integrator there: "
           f"{r.fig('rig_slow_standin_reference_rtf', 'x')} before the soaks, "
           f"{r.fig('rig_slow_standin_reference_rtf_after', 'x')} after)")
          if slow else 'not measured',
          '0 / 0; <= 0.001', '[rig](docs/rig.md#performance)')
    bench('Rigs one machine holds in real time, multibody (reduced)',
          ['fleet_rigs_realtime_multibody', 'fleet_rigs_realtime_reduced'],
          f"{r.fig('fleet_rigs_realtime_multibody')} ({r.fig('fleet_rigs_realtime_reduced')})",
          '>= 2 (>= 4)', '[fleet](docs/fleet.md#how-many-rigs-one-machine-holds)')
    bench('Diagnostic node over DDS, own process (pipeline alone), x real time',
          ['diag_rtf_node_dds', 'diag_rtf_pipeline'],
          f"{r.fig('diag_rtf_node_dds', 'x')} ({r.fig('diag_rtf_pipeline', 'x')})", '>= 50x',
          '[diagnostics](docs/diagnostics.md#measured)')
    bench('Healthy -> damaged to first BPFO detection (mean, worst)',
          ['diag_latency_s', 'diag_latency_max_s'],
          f"{r.fig('diag_latency_s', ' s')}, {r.fig('diag_latency_max_s', ' s')}", '<= 3 s',
          '[diagnostics](docs/diagnostics.md#measured)')
    bench('Recorder: lost at 10x the rig rates; late topic subscribed after (max)',
          ['recorder_loss_10x', 'recorder_late_topic_ms_max'],
          f"{r.fig('recorder_loss_10x', ' lost')}; {r.fig('recorder_late_topic_ms_max', ' ms')}",
          '0; < 500 ms', '[bags](docs/bags.md)')
    cap = r.value('player_rate_cap')
    top = r.value('player_max_rate')
    capped = ' (the `rate` parameter\'s maximum)' if cap is not None and top == cap else ''
    limit = r.value('player_max_rate_limit')
    missed = f' ({limit})' if isinstance(limit, str) and limit.startswith('missed') else ''
    bench('Player: highest rate kept, measured at a subscriber', ['player_max_rate'],
          r.fig('player_max_rate', 'x') + capped + missed, '', '[bags](docs/bags.md)')
    bench('Tacho-less speed error, CWRU (verdicts as with a speed input: shared records, their '
          'bearings; simulated CWRU stand, equal and right)',
          ['tacholess_speed_error_cwru_pct', 'tacholess_verdicts_equal',
           'tacholess_bearings_equal', 'tacholess_sim_verdicts_equal',
           'tacholess_sim_verdicts_right'],
          f"{r.fig('tacholess_speed_error_cwru_pct', ' %')} ({r.fig('tacholess_verdicts_equal')}; "
          f"{r.fig('tacholess_bearings_equal')}; {r.fig('tacholess_sim_verdicts_equal')}, "
          f"{r.fig('tacholess_sim_verdicts_right')})",
          '<= 0.5 %', '[diagnostics](docs/diagnostics.md)')
    bench('Foxglove bridge: accel blocks forwarded under load, both subprotocols; CPU per rig',
          ['foxglove_bridge_accel_forwarded_fraction', 'foxglove_bridge_cpu_pct_per_rig'],
          f"{r.fig('foxglove_bridge_accel_forwarded_fraction')}; "
          f"{r.fig('foxglove_bridge_cpu_pct_per_rig', ' % of a core')}", '1.0',
          '[foxglove](docs/foxglove.md)')
    bench('simulate_dataset, simulated s per wall s per core: reduced (multibody); 1 -> 2 workers',
          ['dataset_sim_s_per_s_reduced', 'dataset_sim_s_per_s_multibody',
           'dataset_sim_speedup_1_to_2_workers'],
          f"{r.fig('dataset_sim_s_per_s_reduced')} ({r.fig('dataset_sim_s_per_s_multibody')}); "
          f"{r.fig('dataset_sim_speedup_1_to_2_workers', 'x')}", '',
          '[datasets](docs/datasets.md#speed)')
    s = r.sim2real
    if s:
        grid = s.get('sim2real_accuracy_order_grid_only')
        grid = '' if grid is None else f"; order-grid features only {grid:.3f}"
        out.append(('Sim-to-real: real CWRU 1 s windows right, classifier trained on simulation '
                    'only (trained on real windows)',
                    f"{s['sim2real_accuracy']:.3f} of {s['sim2real_real_windows']} "
                    f"({s['sim2real_real_trained_accuracy']:.3f}){grid}", '>= 0.9',
                    '[sim2real](reports/sim2real.md)'))
    return out


def table(r: Reports) -> str:
    m = r.bench.get('_meta', {})
    mach = m.get('machine', {})
    yard = m.get('yardstick', {}).get('value', r.bench.get('sim_multibody_reference_rtf', '?'))
    head = (f"Machine: {mach.get('cpu_model', 'unknown CPU')}, {mach.get('cpu_count', '?')} "
            f"cores; its yardstick, the reference integrator, ran {yard}x real "
            f"time{r.stale(['sim_multibody_reference_rtf'])}. Bench run "
            f"{m.get('date_utc', 'never')}{' (partial)' if m.get('partial') else ''}; all keys "
            "with dates: [reports/bench.md](reports/bench.md).")
    lines = [head, '', '| what | measured | goal | detail |', '|---|---|---|---|']
    lines += [f'| {a} | {b} | {c} | {d} |' for a, b, c, d in rows(r)]
    return '\n'.join(lines)


def render(readme_text: str, tbl: str) -> str:
    if BEGIN not in readme_text or END not in readme_text:
        raise SystemExit(f'README has no {BEGIN} ... {END} markers: add them where the table goes')
    head, rest = readme_text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return f'{head}{BEGIN}\n{tbl}\n{END}{tail}'


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='measured_table.py', description=__doc__.splitlines()[0])
    ap.add_argument('--readme', type=Path, default=ROOT / 'README.md')
    ap.add_argument('--reports', type=Path, default=ROOT / 'reports')
    ap.add_argument('--check', action='store_true', help='exit 1 if the README is not up to date')
    ns = ap.parse_args(sys.argv[1:] if argv is None else argv)
    text = ns.readme.read_text()
    new = render(text, table(Reports(ns.reports)))
    if ns.check:
        if new != text:
            print(f'{ns.readme}: the Measured table differs from reports/*.json; run '
                  'tools/measured_table.py', file=sys.stderr)
            return 1
        return 0
    if new != text:
        ns.readme.write_text(new)
    print(f'[measured_table] {ns.readme}: table from {ns.reports}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
