"""What a user of the fleet sees on /diagnostics_agg, the launcher's table and /diagnostics,
over DDS.

- The shipped ``two_rigs.yaml`` (rig1 healthy, rig2 2 mm outer-race spall, reduced model,
  real time, rig2 recorded) through the ``fleet`` launcher for 60 s of streaming: rig1
  reaches OK within ``FIRST_OK_S`` of its first block and stays OK to the end; rig2 is
  ERROR naming BPFO and nothing else in steady state; on the launcher's table the same. The
  one thing a summary may add is the simulation's stream-timing WARN, and only when this side
  saw that rig's blocks come late in the status's window (a machine too loaded for real time).
- One healthy rig whose simulation is killed (SIGKILL) and started again by the test (the
  launcher reports a dead node but does not restart it): the rig goes ERROR naming the
  stopped accelerometer topics (the shaft speed still arrives, so not every item is stale),
  and back to OK once the new stream's first block came. The diagnostic node publishes
  the same status names throughout.

The reduced model (what the shipped file runs): the physics of the bearing does not matter
here, and the faulty rig is still a real detection -- the test asserts BPFO on both sensors
in every summary of its steady state, and nothing on the healthy rig.
"""
import re
import signal
import subprocess
import sys
import time

import psutil
import pytest
import yaml
from test_fleet import _fleet_processes

from bearing_sim.timing import REMEDIES
from rigtest import ROOT, Collector, ros_env, spin_until

pytestmark = [pytest.mark.integration, pytest.mark.slow]
OK, WARN, ERROR, STALE = 0, 1, 2, 3
NAMES = {'data', 'triaxial', 'uniaxial', 'shaft speed'}       # the diagnostic node's,
                                                              # with both sensors
RUN_S = 60.0
#: First block of a rig -> the rig OK for good on /diagnostics_agg [s]: one /diagnostics period of
#: the diagnostic node (1 s) for its data status to say "receiving", one /diagnostics_agg period
#: of fleet_monitor (1 s), and 3 s for the rigs' processes sharing 2 loaded cores.
FIRST_OK_S = 5.0
#: Stream stopped -> the rig ERROR naming it [s]: the diagnostic node's stale_timeout_s (2 s),
#: its /diagnostics period (1 s), the aggregator's period (1 s), and 3 s as above.
STOPPED_S = 7.0
TABLE_ROW = re.compile(r'^(/\w+)\s+(OK|WARN|ERROR|STALE)\s+(\S+)\s+(\d+/\d+ up(?: '
                       r'\([^)]*\))?)\s+(.*)$')


def as_int(b):
    return b[0] if isinstance(b, (bytes, bytearray)) else int(b)


class FirstBlocks:
    """Receive time and first_sample_index of every block on a topic (not the data)."""

    def __init__(self):
        self.items = []

    def __call__(self, m):
        self.items.append((time.monotonic(), int(m.first_sample_index)))

    def first(self, after=-1.0):
        return next((t for t, _ in self.items if t > after), None)


def late_receipts(fb, block_s=0.1, slack_s=0.05):
    """Receive times of the blocks that came more than a block period behind the stream's pace.

    The pace is the earliest any block arrived relative to its place in the stream
    (``t_receive - k block_s``, k counted from the first block's first_sample_index): what an
    on-time block takes from its end to here. A block the simulation counts late (published
    more than a period after its end) arrives at least ``block_s`` minus its compute time behind
    that pace; ``slack_s`` covers the compute time."""
    if len(fb.items) < 2:
        return []
    (_, i0), (_, i1) = fb.items[0], fb.items[1]
    n = i1 - i0
    ks = [(t, (i - i0) / n) for t, i in fb.items]
    pace = min(t - k * block_s for t, k in ks)
    return [t for t, k in ks if t - (pace + k * block_s) > block_s - slack_s]


#: The stream-timing part of a rig's summary, ``stream timing: <the status' message>``: that
#: message has '; ' inside and ends with the remedies, or the launcher's table cut it short.
TIMING_PART = re.compile(r'(?:^|; )stream timing: (?:.*?' + re.escape(REMEDIES) + r'|.*\.\.\.$)')


def discount_earned_timing(t, level, msg, late, window_s=60.0):
    """(level, message) of a rig's summary without its stream-timing part when that part is
    earned: this side saw one of the rig's blocks come late within the status's window. On a
    machine too loaded to keep real time a healthy rig rightly says so (docs/rig.md, "Keeping
    up"); everything else in the summary still counts. ``level`` is an int or a table's text."""
    rest = TIMING_PART.sub('', msg).removeprefix('; ')
    if rest == msg or not any(t - window_s - 2.0 < x < t for x in late):
        return level, msg
    warn_only = level in (WARN, 'WARN')
    ok = OK if isinstance(level, int) else 'OK'
    return (ok if warn_only and not rest else level), rest or 'OK'


def late_counts(diags, node):
    """(receive time, late_blocks) of a simulation node's ``stream timing`` status on
    /diagnostics: how many of its blocks it counted late so far."""
    out = []
    for t, a in list(diags.items):
        for s in a.status:
            vals = {kv.key: kv.value for kv in s.values}
            if s.name == f'{node}: stream timing' and 'late_blocks' in vals:
                out.append((t, int(vals['late_blocks'])))
    return out


def rig_summaries(agg, rig, after=-1.0, before=float('inf')):
    """(receive time, level, message, values) of the rig's status on /diagnostics_agg."""
    return [(t, as_int(s.level), s.message, {kv.key: kv.value for kv in s.values})
            for t, a in list(agg.items) if after < t < before for s in a.status if s.name == rig]


def node_statuses(diags, node, after=-1.0, before=float('inf')):
    """(receive time, {item: (level, message)}) of every /diagnostics array of the node."""
    out = []
    for t, a in list(diags.items):
        if after < t < before:
            st = {s.name.split(': ', 1)[1]: (as_int(s.level), s.message) for s in a.status
                  if s.name.startswith(f'{node}: ')}
            if st:
                out.append((t, st))
    return out


def ok_from(summaries):
    """Receive time from which every summary is OK (None when the last one is not)."""
    t_ok = None
    for t, lv, _, _ in summaries:
        if lv != OK:
            t_ok = None
        elif t_ok is None:
            t_ok = t
    return t_ok


def with_every_name(statuses, names):
    """The node's arrays from the first one holding every item in ``names`` on, and that
    first one's receive time (None: never)."""
    i = next((k for k, (_, st) in enumerate(statuses) if set(names) <= set(st)), None)
    return (statuses[i:], statuses[i][0]) if i is not None else ([], None)


def tables(text):
    """The launcher's status tables: a list of (t [s] since the launcher started, {rig: (level,
    message)})."""
    out = []
    for chunk in text.split('[fleet] t = ')[1:]:
        rows = {}
        lines = chunk.splitlines()
        for line in lines[1:]:
            m = TABLE_ROW.match(line)
            if m:
                rows[m.group(1)] = (m.group(2), m.group(5))
        if rows:
            out.append((float(lines[0].split()[0]), rows))
    return out


def start_fleet(tmp_path, fleet_file):
    """The launcher as a user starts it, in ``tmp_path`` (recorders write to tmp_path/bags):
    (process, its output so far, the time just before it started [s, monotonic])."""
    out = open(tmp_path / 'fleet.out', 'w+')
    t_start = time.monotonic()                    # the launcher's "t = 0" is a little later
    proc = subprocess.Popen([sys.executable, str(ROOT / 'tools' / 'bin' / 'rig-run'),
                             'bearing_fleet', 'fleet',
                             str(fleet_file), '--log-dir', str(tmp_path / 'logs')],
                            env=ros_env(), cwd=tmp_path, stdout=out, stderr=subprocess.STDOUT,
                            start_new_session=True)
    return proc, lambda: (tmp_path / 'fleet.out').read_text(), t_start


def stop_fleet(proc, logs):
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
    try:
        return proc.wait(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        return proc.wait(timeout=10)
    finally:
        for p in _fleet_processes(logs):               # nothing of the fleet outlives the test
            try:
                p.kill()
            except psutil.Error:
                pass


def subscribe(node, rigs):
    from diagnostic_msgs.msg import DiagnosticArray

    from bearing_msgs.msg import AccelerometerBlock
    agg, diags = Collector(), Collector()
    node.create_subscription(DiagnosticArray, '/diagnostics_agg', agg, 100)
    node.create_subscription(DiagnosticArray, '/diagnostics', diags, 100)
    blocks = {}
    for rig in rigs:
        blocks[rig] = FirstBlocks()
        node.create_subscription(AccelerometerBlock, f'{rig}/accel/triaxial', blocks[rig], 100)
    return agg, diags, blocks


def test_shipped_two_rigs_healthy_reads_ok_and_faulty_reads_bpfo_for_60_s(rclpy_node, tmp_path):
    agg, diags, blocks = subscribe(rclpy_node, ['/rig1', '/rig2'])
    fleet, text, t_start = start_fleet(tmp_path,
                                       ROOT / 'bearing_fleet' / 'config' / 'two_rigs.yaml')
    try:
        assert spin_until(rclpy_node,
                          lambda: blocks['/rig1'].first() and blocks['/rig2'].first(), 180.0), \
            text()[-3000:]
        t_first = blocks['/rig1'].first()
        spin_until(rclpy_node, lambda: fleet.poll() is not None,
                   t_first + RUN_S - time.monotonic())
        assert fleet.poll() is None, text()[-3000:]
        t_end = time.monotonic()
    finally:
        rc = stop_fleet(fleet, tmp_path / 'logs')
    assert rc == 0, text()[-3000:]

    # rig1: OK within FIRST_OK_S of its first block, then OK on every /diagnostics_agg to the end
    r1 = rig_summaries(agg, '/rig1', before=t_end)
    late1 = late_receipts(blocks['/rig1'])
    # Late blocks this side cannot have seen: rig1 counted them before its first status after
    # this side's first block, and no more after (on a loaded machine the stream's first blocks
    # come late, and this side matched the new publisher after them). Its WARN for them is as
    # earned as one for blocks seen late: it counts from this side's first block.
    counts = late_counts(diags, '/rig1/simulation')
    assert counts, 'no /rig1/simulation: stream timing status on /diagnostics'
    before = max((c for t, c in counts if t <= t_first + 2.0), default=0)
    if before and not any(c > before for t, c in counts if t > t_first + 2.0):
        late1 = sorted(late1 + [t_first])
    # a stream-timing WARN this side earned (it saw the rig's blocks come late) does not keep rig1
    # from reading OK, here as in every check below: a loaded machine rightly makes a rig say so
    t_ok = ok_from([(t, discount_earned_timing(t, lv, msg, late1)[0], msg, v)
                    for t, lv, msg, v in r1])
    early = [(round(t - t_first, 1), lv, m) for t, lv, m, _ in r1
             if t > t_first and (t_ok is None or t < t_ok)]
    assert t_ok is not None, \
        ([(round(t - t_first, 1), lv, m) for t, lv, m, _ in r1 if lv != OK][-5:],
         'late receipts here', [round(x - t_first, 1) for x in late1],
         'blocks received', len(blocks['/rig1'].items))
    assert t_ok - t_first <= FIRST_OK_S, (t_ok - t_first, early)
    after = [(t, lv, msg) for t, lv, msg, _ in r1 if t >= t_ok]
    assert len(after) >= RUN_S - FIRST_OK_S - 5, len(after)            # one per second
    assert all(discount_earned_timing(t, lv, msg, late1) == (OK, 'OK') for t, lv, msg in after), \
        ([(round(t - t_first, 1), lv, msg) for t, lv, msg in after if lv != OK],
         [round(x - t_first, 1) for x in late1])
    # ... and so is each of its items on /diagnostics, whose names stay the same throughout
    d1, t_all = with_every_name(node_statuses(diags, '/rig1/diagnostic', before=t_end), NAMES)
    assert t_all is not None and t_all - t_first <= FIRST_OK_S, \
        node_statuses(diags, '/rig1/diagnostic')[:8]
    assert all(set(st) == NAMES for _, st in d1), \
        [sorted(st) for _, st in d1 if set(st) != NAMES][:3]
    d1 = [(t, st) for t, st in d1 if t >= t_ok]
    assert all(lv == OK for _, st in d1 for lv, _ in st.values()), \
        [st for _, st in d1 if any(lv != OK for lv, _ in st.values())][:3]
    assert d1[-1][1]['data'][1] == 'receiving /rig1/accel/triaxial, /rig1/accel/uniaxial', d1[-1]

    # rig2: ERROR naming BPFO on both sensors and nothing else, from 10 s after its first ERROR
    # (both sensors' persistence reached) to the end
    r2 = rig_summaries(agg, '/rig2', before=t_end)
    t_err = next((t for t, lv, msg, _ in r2 if lv == ERROR and 'BPFO' in msg), None)
    assert t_err is not None and t_err < t_end - 30.0, \
        [(round(t - t_first, 1), lv, m) for t, lv, m, _ in r2][-10:]
    late2 = late_receipts(blocks['/rig2'])
    steady = [(round(t - t_first, 1), *discount_earned_timing(t, lv, msg, late2), v)
              for t, lv, msg, v in r2 if t >= t_err + 10.0]
    bad = [s for s in steady if not (s[1] == ERROR and s[2] == 'BPFO on triaxial, uniaxial'
                                     and s[3]['faults'] == 'BPFO@triaxial, BPFO@uniaxial'
                                     and s[3]['stale_items'] == '')]
    assert steady and not bad, bad[:5]
    d2 = node_statuses(diags, '/rig2/diagnostic', after=t_err + 10.0, before=t_end)
    assert d2 and all(st['data'][0] == OK and st['shaft speed'][0] == OK for _, st in d2), d2[-1:]

    # the launcher's own table says the same: rig1 OK in every table printed after t_ok (a table's
    # t, counted from the launcher's start, put on this clock from before the launcher started:
    # so these tables were printed after t_ok), rig2 BPFO in every table 10 s after its first ERROR
    tabs = tables(text())
    late = [(t, rows) for t, rows in tabs if t_start + t > t_ok + 1.0]
    assert len(late) >= 8, (len(late), text()[-2000:])         # a table every 5 s for ~55 s
    assert all(discount_earned_timing(t_start + t, *rows['/rig1'], late1) == ('OK', 'OK')
               for t, rows in late), \
        [rows['/rig1'] for _, rows in late]
    tabs2 = [(t, rows) for t, rows in tabs if t_start + t > t_err + 10.0]
    assert tabs2 and all(discount_earned_timing(t_start + t, *rows['/rig2'], late2)
                         == ('ERROR', 'BPFO on triaxial, uniaxial') for t, rows in tabs2), \
        [rows['/rig2'] for _, rows in tabs2]
    assert list((tmp_path / 'bags').glob('rig2_*')), 'the shipped file records rig2'
    print(f'rig1 first block -> OK for good {t_ok - t_first:.2f} s (after its first block: '
          f'{early}); rig2 first block -> ERROR BPFO {t_err - blocks["/rig2"].first():.2f} s; '
          f'{len(after)} OK / {len(steady)} BPFO '
          'summaries')


def test_a_killed_simulation_names_the_stopped_stream_and_a_restarted_one_reads_ok(rclpy_node,
                                                                                   tmp_path):
    fleet_file = tmp_path / 'fleet.yaml'
    fleet_file.write_text(yaml.safe_dump({
        'status_period_s': 2.0, 'monitor': True,
        'rigs': [{'namespace': 'rig1', 'preset': 'seed_600rpm', 'condition': 'healthy',
                  'model_mode': 'reduced'}]}))
    agg, diags, blocks = subscribe(rclpy_node, ['/rig1'])
    logs = tmp_path / 'logs'
    fleet, text, _ = start_fleet(tmp_path, fleet_file)
    sim2 = None
    try:
        assert spin_until(rclpy_node, lambda: blocks['/rig1'].first(), 180.0), text()[-3000:]
        t_first = blocks['/rig1'].first()
        assert spin_until(rclpy_node,
                          lambda: any(lv == OK for _, lv, _, _ in rig_summaries(agg, '/rig1')),
                          FIRST_OK_S + 10.0), rig_summaries(agg, '/rig1')[-3:]
        t_ok = next(t for t, lv, _, _ in rig_summaries(agg, '/rig1') if lv == OK)
        assert t_ok - t_first <= FIRST_OK_S, (t_ok - t_first, rig_summaries(agg, '/rig1')[-8:])
        spin_until(rclpy_node, lambda: False, 5.0)

        # kill the rig's simulation; keep its command line to start it again
        (sim,) = [p for p in _fleet_processes(logs) if any(a.endswith('/bearing_sim/simulation')
                                                            for a in p.info['cmdline'])]
        cmd = sim.info['cmdline']
        sim.kill()
        t_kill = time.monotonic()

        def stopped():
            return [(t, msg, v) for t, lv, msg, v in rig_summaries(agg, '/rig1', after=t_kill)
                    if lv == ERROR and '/rig1/accel/triaxial stopped' in msg
                    and '/rig1/accel/uniaxial stopped' in msg]
        assert spin_until(rclpy_node, stopped, 30.0), rig_summaries(agg, '/rig1',
                                                                    after=t_kill)[-3:]
        t_err, msg, vals = stopped()[0]
        assert t_err - t_kill <= STOPPED_S, (t_err - t_kill, msg)
        assert msg.startswith('data stale (/rig1/accel/triaxial stopped'), msg
        # not STALE: the shaft speed still arrives, so
        # one item is live (the aggregator's rule); the
        # killed simulation's own stream timing stopped too, stale once the monitor's
        # stale_timeout_s (5 s) passed since its last copy
        stale = set(vals['stale_items'].split(', ')) - {'/rig1/simulation: stream timing'}
        assert stale == {'/rig1/diagnostic: data', '/rig1/diagnostic: triaxial',
                         '/rig1/diagnostic: uniaxial'}, vals
        assert 'killed by signal 9 (SIGKILL)' in text()
        spin_until(rclpy_node, lambda: False, 3.0)             # the rig stays down a while

        # the simulation again, as the launcher started it: a new stream, its index from 0 again
        # (it starts once the diagnostic node's subscription is there; this test's own
        # subscription may match the new publisher a few blocks later)
        last_index = blocks['/rig1'].items[-1][1]
        sim2 = subprocess.Popen(cmd, env=ros_env(), cwd=tmp_path,
                                stdout=open(tmp_path / 'sim2.log', 'wb'),
                                stderr=subprocess.STDOUT, start_new_session=True)
        t_restart = time.monotonic()
        assert spin_until(rclpy_node, lambda: blocks['/rig1'].first(t_restart), 120.0), \
            (tmp_path / 'sim2.log').read_text()[-2000:]
        t_first2 = blocks['/rig1'].first(t_restart)
        assert next(i for t, i in blocks['/rig1'].items if t == t_first2) < last_index
        ok2 = lambda: [t for t, lv, _, _ in rig_summaries(agg, '/rig1', after=t_first2)  # noqa: E731
                       if lv == OK]
        assert spin_until(rclpy_node, ok2, FIRST_OK_S + 10.0), rig_summaries(agg, '/rig1',
                                                                             after=t_restart)[-3:]
        t_ok2 = ok2()[0]
        assert t_ok2 - t_first2 <= FIRST_OK_S, (t_ok2 - t_first2,
                                                rig_summaries(agg, '/rig1', after=t_restart))
        spin_until(rclpy_node, lambda: False, 15.0)
        t_end = time.monotonic()
    finally:
        if sim2 is not None and sim2.poll() is None:
            sim2.send_signal(signal.SIGINT)
            try:
                sim2.wait(timeout=20)
            except subprocess.TimeoutExpired:
                sim2.kill()
        rc = stop_fleet(fleet, logs)
    assert rc == 1 and 'failed: /rig1/simulation: killed by signal 9' in text(), text()[-2000:]
    down = [(round(t - t_kill, 1), lv, m) for t, lv, m,
            _ in rig_summaries(agg, '/rig1', after=t_err, before=t_restart)]
    assert len(down) >= 2 and all(lv == ERROR and m.startswith('data stale (/rig1/accel/triaxial '
                                                               'stopped')
                                  and '/rig1/accel/uniaxial stopped' in m for _, lv,
                                  m in down), down
    back = [(round(t - t_first2, 1), lv, m) for t, lv, m,
            _ in rig_summaries(agg, '/rig1', after=t_ok2, before=t_end)]
    assert len(back) >= 12 and all(lv == OK for _, lv, _ in back), back

    # the diagnostic node alone: the same four names in every /diagnostics array from the first
    # block on; data OK while receiving, STALE naming both topics while the stream is down
    d, t_all = with_every_name(node_statuses(diags, '/rig1/diagnostic', before=t_end), NAMES)
    assert t_all is not None and t_all - t_first <= FIRST_OK_S, node_statuses(
        diags, '/rig1/diagnostic')[:8]
    assert all(set(st) == NAMES for _, st in d), [sorted(st) for _,
                                                  st in d if set(st) != NAMES][:3]
    down = [st for t, st in d if t_err <= t <= t_restart]
    assert down and all(st['data'][0] == STALE and '/rig1/accel/triaxial stopped' in st['data'][1]
                        and '/rig1/accel/uniaxial stopped' in st['data'][1]
                        for st in down), down[:2]
    assert all(st['triaxial'][0] == STALE and st['shaft speed'][0] == OK for st in down), down[:2]
    up = [st for t, st in d if t >= t_ok2]
    assert up and all(lv == OK for st in up for lv, _ in st.values()), up[:2]
    print(f'first block -> rig OK {t_ok - t_first:.2f} s; kill -> rig ERROR {t_err - t_kill:.2f} '
          f's; restarted first block -> rig OK {t_ok2 - t_first2:.2f} s')
