"""The simulation says so when it cannot keep up: its ``stream timing`` status on /diagnostics
and its log, over DDS (speed_profile and simulation as separate processes, real time).

- Expensive: the reference integrator at ``model_rate_hz:=307200`` costs ~80 ms of CPU per
  0.1 s block on this 2-core EPYC on its own (bearing_sim.model with the rig chain, measured
  outside the node); the simulation runs pinned to core 0 (``taskset -c 0``) beside a busy-loop
  process pinned there too, so the kernel gives it at most about half that core and a block
  takes about 1.6 periods of wall time: more than twice the 70 % threshold, and more still when
  other work shares the core. Within 5 s of its first block the log says "cannot keep up"
  with the measured ratio and the remedies, and /diagnostics carries WARN under
  ``/<ns>/simulation: stream timing`` (hardware_id ``<ns>/daq``).
- Cheap: the reduced model, not pinned: ~5 ms per block (5 % of the period), OK "keeping up"
  with its ratio in every status from the check on, the ratio far under 70 % even on a loaded
  machine (the test asserts < 35 %).
"""
import subprocess
import sys

import pytest

from rigtest import Collector, NodeProcess, ros_env, spin_until

pytestmark = pytest.mark.integration
#: The issue's figure: the warning within this long of the first block [s].
WARN_WITHIN_S = 5.0


def as_int(b):
    return b[0] if isinstance(b, (bytes, bytearray)) else int(b)


def timing_statuses(diags, name):
    """(receive time, level, message, values, hardware_id) of every status named ``name``."""
    return [(t, as_int(s.level), s.message, {kv.key: kv.value for kv in s.values}, s.hardware_id)
            for t, a in list(diags.items) for s in a.status if s.name == name]


def start_rig(rclpy_node, start_node, tmp_path, ns, sim_args, prefix=()):
    from diagnostic_msgs.msg import DiagnosticArray

    from bearing_msgs.msg import AccelerometerBlock
    diags, blocks = Collector(), Collector()
    rclpy_node.create_subscription(DiagnosticArray, '/diagnostics', diags, 200)
    rclpy_node.create_subscription(AccelerometerBlock, f'/{ns}/accel/triaxial', blocks, 200)
    sim = NodeProcess('bearing_sim', 'simulation', ['--ros-args', '-r', f'__ns:=/{ns}', *sim_args],
                      ros_env(), tmp_path, prefix=prefix)
    sp = start_node('bearing_sim', 'speed_profile', '--ros-args', '-r', f'__ns:=/{ns}', '-p',
                    'preset:=seed_600rpm')
    return sim, sp, diags, blocks


def test_an_expensive_rig_on_a_shared_core_warns_in_its_log_and_on_diagnostics(rclpy_node,
                                                                               start_node,
                                                                               tmp_path):
    burner = subprocess.Popen(['taskset', '-c', '0', sys.executable, '-c', 'while True: pass'])
    sim = None
    try:
        sim, sp, diags, blocks = start_rig(
            rclpy_node, start_node, tmp_path, 'slow_rig',
            ['-p', 'integrator:=reference', '-p', 'model_rate_hz:=307200.0'],
            prefix=('taskset', '-c', '0'))
        assert spin_until(rclpy_node, lambda: len(blocks) > 0, 180.0), (sim.output()[-2000:],
                                                                        sp.output()[-1000:])
        t_first = blocks.items[0][0]
        name = '/slow_rig/simulation: stream timing'

        def warned():
            return [s for s in timing_statuses(diags, name) if s[1] == 1 and s[0] > t_first]
        assert spin_until(rclpy_node, warned, 30.0), (timing_statuses(diags, name)[-3:],
                                                      sim.output()[-2000:])
        t, _, msg, vals, hw = warned()[0]
        assert t - t_first <= WARN_WITHIN_S, (t - t_first, msg)
        assert hw == 'slow_rig/daq'
        assert (msg.startswith('cannot keep up: a block takes ')
                and 'model_mode:=reduced' in msg), msg
        assert float(vals['compute_ratio']) > 0.7, vals
        # before the first block arrived here the same name said OK: not streaming yet, or (once
        # the first states came and the first blocks were computing, or a status overtook the
        # first block on its way here) measuring; one name throughout
        before = [(lv, m) for t, lv, m, _, _ in timing_statuses(diags, name) if t < t_first]
        assert all(lv == 0 and (m == 'not streaming yet'
                                or m.startswith('measuring the compute per block ('))
                   for lv, m in before), before
        # the log: one warning with the ratio and every remedy, before the status said it
        assert sim.wait_for_output('cannot keep up in real time', 5.0), sim.output()[-2000:]
        line = next(ln for ln in sim.output().splitlines() if 'cannot keep up in real time' in ln)
        assert '[WARN]' in line and '% of its period' in line, line
        for remedy in ('model_mode:=reduced', 'fast_clock:=true', 'use_sim_time:=true',
                       'fewer rigs per machine'):
            assert remedy in line, (remedy, line)
        print(f'first block -> WARN on /diagnostics {t - t_first:.2f} s; compute ratio '
              f'{vals["compute_ratio"]} (CPU {vals["compute_cpu_ratio"]}); {msg}')
    finally:
        burner.kill()
        burner.wait(timeout=10)
        if sim is not None:
            sim.stop()


def test_a_cheap_rig_reads_ok_with_its_compute_ratio(rclpy_node, start_node, tmp_path):
    sim, sp, diags, blocks = start_rig(rclpy_node, start_node, tmp_path, 'quick_rig',
                                       ['-p', 'model_mode:=reduced'])
    try:
        assert spin_until(rclpy_node, lambda: len(blocks) > 0, 120.0), (sim.output()[-2000:],
                                                                        sp.output()[-1000:])
        t_first = blocks.items[0][0]
        name = '/quick_rig/simulation: stream timing'
        spin_until(rclpy_node, lambda: False, WARN_WITHIN_S + 3.0)
        after = [s for s in timing_statuses(diags, name) if s[0] > t_first]
        assert len(after) >= WARN_WITHIN_S, after                        # one a second
        assert all(lv == 0 for _, lv, _, _, _ in after), [(round(t - t_first, 1), m) for t, lv, m,
                                                          _, _ in after]
        checked = [s for s in after if s[2].startswith('keeping up: a block takes ')]
        assert checked and checked[0][0] - t_first <= WARN_WITHIN_S, after[:6]
        ratios = [float(v['compute_ratio']) for _, _, _, v, _ in checked]
        assert max(ratios) < 0.35, ratios
        assert {hw for *_, hw in after} == {'quick_rig/daq'}
        assert 'cannot keep up' not in sim.output()
        print(f'first block -> OK "keeping up" {checked[0][0] - t_first:.2f} s; ratios {ratios}; '
              f'last values {checked[-1][3]}')
    finally:
        sim.stop()
