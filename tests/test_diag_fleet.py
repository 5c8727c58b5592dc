"""Two rigs on one graph: each /diagnostics status follows its own rig.

Rig 1 (namespace /rig1, healthy) and rig 2 (/rig2, 2 mm outer-race spall) each run
speed_profile + simulation (fast /clock, remapped to /<rig>/clock so the two clocks do
not mix) + diagnostic as separate processes. /diagnostics is global; the test subscribes
to it once and checks that the statuses carry the node's fully qualified name and the
rig in hardware_id, that rig 2's triaxial status reaches ERROR naming BPFO while rig 1's
stays OK (no fault), and that no name or hardware_id is shared between the rigs.

A rig in /clock mode streams its 8 s in about a second of wall time, and its diagnostic node
reports the last window's verdict until the data is stale_timeout_s old. So each rig's stream
starts only once the test has matched that rig's diagnostic node on /diagnostics and
fault_detection (a volatile subscription misses what is published before it matched: in a CI
run rig 1's few OK statuses went by before that), and the diagnostic nodes run with
stale_timeout_s 5 s, so that a healthy rig gives about ten OK statuses, not three or four.
"""
import pytest

from rigtest import Collector, spin_until, wait_matched

pytestmark = [pytest.mark.integration, pytest.mark.slow]


def as_int(b):
    return b[0] if isinstance(b, (bytes, bytearray)) else int(b)


def start_rig(start_node, node, ns, condition, diag_sub, fault_sub, n_diag):
    """The rig's nodes; its stream starts once the test has matched the ``n_diag``-th diagnostic
    node."""
    remap = ['-r', f'__ns:=/{ns}', '-r', f'/clock:=/{ns}/clock']
    diag = start_node('bearing_diag', 'diagnostic', '--ros-args', *remap, '-p',
                      'use_sim_time:=true',
                      '-p', 'diagnostics_period_s:=0.5', '-p', 'stale_timeout_s:=5.0', '-p',
                      'publish_spectra:=false')
    assert diag.wait_for_output('diagnosing bearing ER16K', 60.0), diag.output()
    matched = wait_matched(node, [fault_sub]) and spin_until(
        node, lambda: diag_sub.get_publisher_count() >= n_diag, 60.0)
    assert matched, f'{ns}: the test did not match the diagnostic node\n{diag.output()[-1500:]}'
    # the profile's first state waits for both consumers (wait_for_subscribers), and the
    # /clock that triggers it only once the diagnostic node's side of the shaft_state match is
    # complete: a volatile subscription drops what comes before, and the windows it missed were
    # analysed on the vibration estimate (as in test_diag_rig)
    start_node('bearing_sim', 'speed_profile', '--ros-args', *remap, '-p', 'use_sim_time:=true',
               '-p', 'profile:=constant', '-p', 'motor_speed_rpm:=1500.0', '-p',
               'wait_for_subscribers:=2')
    assert diag.wait_for_output(f'/{ns}/shaft_state: matched 1', 60.0), diag.output()[-1500:]
    sim = start_node('bearing_sim', 'simulation', '--ros-args', *remap, '-p', 'fast_clock:=true',
                     '-p', f'condition:={condition}', '-p', 'duration_s:=8.0', '-p',
                     'start_after_subscribers:=1')
    return diag, sim


def test_two_rigs_each_status_follows_its_own_rig(rclpy_node, start_node):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

    from bearing_msgs.msg import FaultDetection
    diags, f1, f2 = Collector(), Collector(), Collector()
    sub_diag = rclpy_node.create_subscription(DiagnosticArray, '/diagnostics', diags, 200)
    sub_f1 = rclpy_node.create_subscription(FaultDetection, '/rig1/fault_detection', f1, 500)
    sub_f2 = rclpy_node.create_subscription(FaultDetection, '/rig2/fault_detection', f2, 500)
    d1, s1 = start_rig(start_node, rclpy_node, 'rig1', 'healthy', sub_diag, sub_f1, 1)
    d2, s2 = start_rig(start_node, rclpy_node, 'rig2', 'outer_race', sub_diag, sub_f2, 2)
    ok, err = as_int(DiagnosticStatus.OK), as_int(DiagnosticStatus.ERROR)

    def seen(name):
        return [(as_int(s.level), s.message, s.hardware_id, {kv.key: kv.value for kv in s.values})
                for a in diags.msgs() for s in a.status if s.name == name]

    def done():
        healthy = [
            v for lv, msg, _,
            v in seen('/rig1/diagnostic: triaxial') if lv == ok and msg == 'no bearing fault']
        # the status and the detection come on two topics: wait for both (DDS keeps no order
        # between topics)
        return (any(lv == err and 'BPFO' in msg for lv, msg, _,
                    _ in seen('/rig2/diagnostic: triaxial'))
                and any(m.fault_type == 'BPFO' and m.detected for m in f2.msgs())
                and len(healthy) >= 3)
    assert spin_until(rclpy_node, done, 240.0), (
        {n: seen(n)[-2:] for n in ('/rig1/diagnostic: triaxial', '/rig2/diagnostic: triaxial')},
        d1.output()[-1500:], s1.output()[-1500:], d2.output()[-1500:], s2.output()[-1500:])
    # each status follows its own rig: rig 1 never ERROR, its windows at its own live speed: its
    # shaft_state, or its tachometer for a last window that the shaft states stop short of (the
    # documented precedence, bearing_diag.speed_arbiter), never a parameter or an estimate
    r1 = seen('/rig1/diagnostic: triaxial')
    assert not any(lv == err for lv, _, _, _ in r1), [m for lv, m, _, _ in r1 if lv == err]
    r1_ok = [v for _, msg, _, v in r1 if msg == 'no bearing fault']
    assert all(v['speed_source'] in ('shaft_state', 'tachometer') for v in r1_ok), \
        [(v['data_age_s'], v.get('window_start_s'), v['speed_source']) for v in r1_ok]
    assert {hw for _, _, hw, _ in r1} == {'rig1/triaxial'}
    assert {hw for _, _, hw, _ in seen('/rig2/diagnostic: triaxial')} == {'rig2/triaxial'}
    assert any(m.fault_type == 'BPFO' and m.detected for m in f2.msgs())
    assert not any(m.detected for m in f1.msgs())
    # every status of a rig carries its node's name (the diagnostic node's, or the simulation's
    # stream timing, once a second: the fast streams can end before it first came) and its rig;
    # none is shared
    timing = ('/rig1/simulation: stream timing', '/rig2/simulation: stream timing')
    assert spin_until(rclpy_node, lambda: all(seen(n) for n in timing), 30.0), \
        (s1.output()[-1500:], s2.output()[-1500:])
    by_rig = {'rig1': set(), 'rig2': set()}
    for a in diags.msgs():
        for s in a.status:
            rig = s.name.split('/')[1]
            assert (s.name.startswith((f'/{rig}/diagnostic: ', f'/{rig}/simulation: '))
                    and s.hardware_id.split('/')[0] == rig), s.name
            by_rig[rig].add((s.name, s.hardware_id))
    assert by_rig['rig1'] and by_rig['rig2']
    names = [{n for n, _ in v} for v in by_rig.values()]
    hws = [{h for _, h in v} for v in by_rig.values()]
    assert not names[0] & names[1] and not hws[0] & hws[1]
    assert '/rig2/diagnostic: shaft speed' in names[1] and 'rig2' in hws[1]
    assert ('/rig1/simulation: stream timing', 'rig1/daq') in by_rig['rig1']
    assert ('/rig2/simulation: stream timing', 'rig2/daq') in by_rig['rig2']
