"""The diagnostic node's /diagnostics under bad or restarted input, over DDS.

A talker in the test process publishes crafted AccelerometerBlocks to a diagnostic node
started as a separate process. Statuses are matched by their sensor suffix (``...: bad``),
so each test fails on the behaviour it is about, not on the status naming.
"""
import array

import numpy as np
import pytest
from test_diag_node import as_int, cwru_de

from rigtest import Collector, spin_until

pytestmark = pytest.mark.integration
FS = 12000.0
BLK = 1200                       # 0.1 s blocks


def block(i0, x, sensor, fs=FS, stamp_s=None, axes=('+y',)):
    from bearing_msgs.msg import AccelerometerBlock
    m = AccelerometerBlock(sensor_id=sensor, sample_rate_hz=fs, first_sample_index=i0,
                           num_samples=x.size,
                           channel_names=['drive_end'], channel_axes=list(axes))
    t_ns = round((i0 / FS if stamp_s is None else stamp_s) * 1e9)
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(t_ns, 10**9)
    m.data = array.array('f', x.astype(np.float32).tobytes())
    return m


def start_diag(start_node, topic, *extra):
    node = start_node('bearing_diag', 'diagnostic', '--ros-args', '-p', 'bearing:=SKF_6205_2RS',
                      '-p', 'shaft_speed_rpm:=1797.0', '-p', f'accel_topics:=[{topic}]',
                      '-p', 'diagnostics_period_s:=0.2', '-p', 'publish_spectra:=false', *extra)
    assert node.wait_for_output('diagnosing bearing', 30.0), node.output()
    return node


def setup(rclpy_node, topic):
    from diagnostic_msgs.msg import DiagnosticArray

    from bearing_msgs.msg import AccelerometerBlock, FaultDetection
    diags, faults = Collector(), Collector()
    rclpy_node.create_subscription(DiagnosticArray, '/diagnostics', diags, 200)
    rclpy_node.create_subscription(FaultDetection, 'fault_detection', faults, 500)
    pub = rclpy_node.create_publisher(AccelerometerBlock, topic, 500)
    assert spin_until(rclpy_node, lambda: pub.get_subscription_count() > 0, 20.0)
    assert spin_until(rclpy_node, lambda: rclpy_node.count_publishers('/diagnostics') > 0, 20.0)
    return diags, faults, pub


def send(rclpy_node, pub, msgs):
    for m in msgs:
        pub.publish(m)
        spin_until(rclpy_node, lambda: False, 0.04)          # ~2.5x real time: no
                                                             # loss on a busy machine


def statuses(diags, sensor, after=-1.0):
    """(receive time, level, message) of the sensor's statuses received after ``after``."""
    return [(t, as_int(s.level), s.message) for t, a in list(diags.items) if t > after
            for s in a.status if s.name.endswith(f': {sensor}')]


def test_a_block_with_a_zero_or_negative_sample_rate_is_warn_never_error(rclpy_node, start_node):
    """Healthy data with two blocks whose sample_rate_hz is 0 and -12000: WARN naming the field."""
    from diagnostic_msgs.msg import DiagnosticStatus
    node = start_diag(start_node, 'accel/rate')
    diags, faults, pub = setup(rclpy_node, 'accel/rate')
    x = np.random.default_rng(5).normal(0.0, 1.0, int(5 * FS))
    msgs = [block(i, x[i:i + BLK], 'rate') for i in range(0, x.size, BLK)]
    msgs[20].sample_rate_hz = 0.0
    msgs[30].sample_rate_hz = -12000.0
    send(rclpy_node, pub, msgs)
    # windows go on after the bad blocks (they are skipped, the stream sees a gap)
    assert spin_until(rclpy_node, lambda: any(m.header.stamp.sec >= 3 for m in faults.msgs()),
                      20.0), node.output()
    spin_until(rclpy_node, lambda: False, 0.5)
    seen = statuses(diags, 'rate')
    assert any(lv == as_int(DiagnosticStatus.WARN) and 'sample_rate_hz' in msg for _, lv,
               msg in seen), seen
    assert not any(lv == as_int(DiagnosticStatus.ERROR) for _, lv, msg in seen), \
        [msg for _, lv, msg in seen if lv == as_int(DiagnosticStatus.ERROR)]
    assert not any(m.detected for m in faults.msgs())
    assert node.alive()


def test_after_a_publisher_restart_the_status_starts_from_collecting(rclpy_node, start_node):
    """An outer-race stream reaches ERROR, stops (STALE), and a new stream from index 0 starts
    with healthy data: from then on no ERROR (the old verdict) is shown, first 'collecting'."""
    import time

    from diagnostic_msgs.msg import DiagnosticStatus
    node = start_diag(start_node, 'accel/rst', '-p', 'stale_timeout_s:=1.0', '-p', 'hop_s:=0.25')
    diags, faults, pub = setup(rclpy_node, 'accel/rst')
    x, _ = cwru_de('12k_Drive_End_OR007@6_0_130')
    send(rclpy_node, pub, [block(i, x[i:i + BLK], 'rst') for i in range(0, int(4 * FS), BLK)])
    err = as_int(DiagnosticStatus.ERROR)
    assert spin_until(rclpy_node, lambda: any(lv == err and 'BPFO' in msg for _, lv,
                                              msg in statuses(diags, 'rst')),
                      20.0), (statuses(diags, 'rst')[-3:], node.output()[-2000:])
    t_stop = time.monotonic()
    stale = as_int(DiagnosticStatus.STALE)
    assert spin_until(rclpy_node, lambda: any(lv == stale for _, lv,
                                              _ in statuses(diags, 'rst', t_stop)), 20.0)
    t_stale = max(t for t, lv, _ in statuses(diags, 'rst', t_stop) if lv == stale)
    # the publisher restarts: a new healthy stream, first_sample_index and stamps from 0 again
    y = np.random.default_rng(6).normal(0.0, 1.0, int(3 * FS))
    send(rclpy_node, pub, [block(i, y[i:i + BLK], 'rst') for i in range(0, y.size, BLK)])
    assert spin_until(rclpy_node, lambda: any('no bearing fault' in msg for _, _, msg in
                                              statuses(diags, 'rst', t_stale)), 20.0), \
        statuses(diags, 'rst', t_stale)
    after = [(lv, msg) for _, lv, msg in statuses(diags, 'rst', t_stale)]
    assert not any(lv == err for lv, _ in after), after
    first = next(msg for lv, msg in after if lv != stale)
    assert first.startswith('collecting the first window'), after
    assert 'stream restarted' in node.output()


def test_inconsistent_axes_and_stamp_are_accepted_and_warned_once_naming_the_field(rclpy_node,
                                                                                   start_node):
    """channel_axes empty on every block, and one block's stamp 10 samples late: the blocks are
    analysed (detections go on), /diagnostics WARNs naming each field, the log warns once each."""
    from diagnostic_msgs.msg import DiagnosticStatus
    node = start_diag(start_node, 'accel/odd')
    diags, faults, pub = setup(rclpy_node, 'accel/odd')
    x = np.random.default_rng(7).normal(0.0, 1.0, int(4 * FS))
    msgs = [block(i, x[i:i + BLK], 'odd', axes=()) for i in range(0, x.size, BLK)]
    msgs[15] = block(15 * BLK, x[15 * BLK:16 * BLK], 'odd', axes=(), stamp_s=(15 * BLK + 10) / FS)
    send(rclpy_node, pub, msgs)
    warn = as_int(DiagnosticStatus.WARN)

    def warned(field):
        return any(lv == warn and field in msg for _, lv, msg in statuses(diags, 'odd'))
    assert spin_until(rclpy_node, lambda: warned('channel_axes') and warned('header.stamp'),
                      20.0), \
        statuses(diags, 'odd')[-3:]
    assert spin_until(rclpy_node, lambda: any(m.header.stamp.sec >= 2 for m in faults.msgs()),
                      20.0)
    out = node.output()
    assert out.count('channel_axes has 0 entries for 1 channel_names') == 1, out[-2000:]
    assert out.count('samples off first_sample_index / sample_rate_hz') == 1, out[-2000:]
    assert '+10.0 samples' in out


def test_a_short_detection_between_two_statuses_is_reported_as_error_once(rclpy_node, start_node):
    """/diagnostics reports the worst window since the last status: 1.6 s of
    outer-race record, then 3 s of the healthy record (decimated 48 -> 12 kHz) on the same stream,
    all sent within one 5 s status period. The alarm windows lie between two statuses and the last
    window is healthy, so a report of the last window only would never show ERROR. Expected:
    exactly one
    ERROR status naming BPFO ("worst of N windows"), and the status after it OK."""
    import time

    from diagnostic_msgs.msg import DiagnosticStatus
    node = start_node('bearing_diag', 'diagnostic', '--ros-args', '-p', 'bearing:=SKF_6205_2RS',
                      '-p', 'shaft_speed_rpm:=1797.0', '-p', 'accel_topics:=[accel/short]',
                      '-p', 'diagnostics_period_s:=5.0', '-p', 'stale_timeout_s:=30.0',
                      '-p', 'publish_spectra:=false')
    assert node.wait_for_output('diagnosing bearing', 30.0), node.output()
    diags, faults, pub = setup(rclpy_node, 'accel/short')
    fault, _ = cwru_de('12k_Drive_End_OR007@6_0_130')
    from scipy.signal import decimate

    from realdata import cwru
    x48, fs48, _ = cwru('normal_0_97')                  # the healthy record is at 48 kHz
    healthy = decimate(x48, int(fs48 // FS), ftype='fir')
    n_fault, n_healthy = int(1.6 * FS), int(3.0 * FS)
    x = np.concatenate([fault[:n_fault], healthy[:n_healthy]])
    # start right after a status, so the 1.8 s burst falls inside one 5 s period
    seen = len(diags)
    assert spin_until(rclpy_node, lambda: len(diags) > seen, 20.0)
    t_send = time.monotonic()
    send(rclpy_node, pub, [block(i, x[i:i + BLK], 'short') for i in range(0, x.size, BLK)])
    ok, err = as_int(DiagnosticStatus.OK), as_int(DiagnosticStatus.ERROR)
    # two more statuses after the burst: the one holding its windows, and the next
    assert spin_until(rclpy_node, lambda: len(statuses(diags, 'short', t_send)) >= 2,
                      20.0), node.output()[-2000:]
    detected = [m for m in faults.msgs() if m.fault_type == 'BPFO' and m.detected]
    assert detected, 'the outer-race part raised no BPFO detection'
    assert all(m.header.stamp.sec < 1.6 for m in detected), [m.header.stamp.sec for m in detected]
    after = [(lv, msg) for _, lv, msg in statuses(diags, 'short', t_send)]
    errors = [msg for lv, msg in after if lv == err]
    assert len(errors) == 1 and 'BPFO' in errors[0], after
    assert 'worst of' in errors[0], after          # the last window of that
                                                   # period was not the alarm
    i = next(k for k, (lv, _) in enumerate(after) if lv == err)
    assert after[i + 1][0] == ok, after


def test_every_status_name_stays_and_data_says_which_topic_delivers(rclpy_node, start_node):
    """The diagnostic node alone: its data status is in every /diagnostics array for the node's
    lifetime (STALE before the first block, OK "receiving" while blocks come, STALE naming the
    topic when they stop), and so is the sensor's once its first block came. A healthy stream
    reads OK on every item within 1 s of its first block (a 0.2 s status period, the rest for a
    loaded machine); a new outer-race stream after the stop reads ERROR naming BPFO on the
    sensor and OK on everything else."""
    import time

    from diagnostic_msgs.msg import DiagnosticStatus
    node = start_diag(start_node, 'accel/life', '-p', 'stale_timeout_s:=1.0')
    diags, faults, pub = setup(rclpy_node, 'accel/life')
    ok, err, stale = (
        as_int(x) for x in (DiagnosticStatus.OK, DiagnosticStatus.ERROR, DiagnosticStatus.STALE))
    assert spin_until(rclpy_node, lambda: statuses(diags, 'data'), 10.0)
    assert statuses(diags, 'data')[0][1:] == (stale,
                                              'no accelerometer data received yet on /accel/life')

    def arrays(after, before=float('inf')):
        return [(t, {s.name: (as_int(s.level), s.message) for s in a.status}) for t,
                a in list(diags.items)
                if after < t < before]
    # a healthy stream: OK on every item from its first block on
    t0 = time.monotonic()
    x = np.random.default_rng(8).normal(0.0, 1.0, int(5 * FS))
    send(rclpy_node, pub, [block(i, x[i:i + BLK], 'life') for i in range(0, x.size, BLK)])
    t_stop = time.monotonic()
    healthy = arrays(t0 + 1.0, t_stop)
    names = {'/diagnostic: data', '/diagnostic: life', '/diagnostic: shaft speed'}
    assert healthy and all(set(st) == names for _, st in healthy), [sorted(st) for _,
                                                                    st in healthy[:3]]
    assert all(lv == ok for _, st in healthy for lv, _ in st.values()), \
        [st for _, st in healthy if any(lv != ok for lv, _ in st.values())][:3]
    assert healthy[-1][1]['/diagnostic: data'] == (ok, 'receiving /accel/life')
    # the stream stops: data and the sensor STALE, the data status naming the topic; no name leaves
    assert spin_until(rclpy_node, lambda: any(lv == stale for _, lv,
                                              _ in statuses(diags, 'data', t_stop + 1.0)),
                      10.0), statuses(diags, 'data', t_stop)[-3:]
    t_stale = time.monotonic()
    down = arrays(t_stale - 0.1)
    _, st = down[-1]
    assert (st['/diagnostic: data'][0] == stale
            and st['/diagnostic: data'][1].startswith('/accel/life stopped')), st
    assert st['/diagnostic: life'][0] == stale and st['/diagnostic: shaft speed'][0] == ok, st
    # a new stream from index 0 on the same topic, now from an outer-race record
    y, _ = cwru_de('12k_Drive_End_OR007@6_0_130')
    t_new = time.monotonic()
    send(rclpy_node, pub, [block(i, y[i:i + BLK], 'life') for i in range(0, int(4 * FS), BLK)])
    assert spin_until(rclpy_node, lambda: any(lv == err for _, lv,
                                              _ in statuses(diags, 'life', t_new)), 20.0), \
        (statuses(diags, 'life', t_new)[-3:], node.output()[-2000:])
    spin_until(rclpy_node, lambda: False, 0.5)
    t_end = time.monotonic()
    alarm = [st for _, st in arrays(t_new, t_end) if st['/diagnostic: life'][0] == err]
    assert alarm and all('BPFO' in st['/diagnostic: life'][1] for st in alarm), alarm[:2]
    assert all(st['/diagnostic: data'] == (ok, 'receiving /accel/life')
               and st['/diagnostic: shaft speed'][0] == ok
               for st in alarm), alarm[:2]
    assert all(set(st) == names for _, st in arrays(t0 + 1.0)), 'a status name left the report'
