"""The diagnostic node as a separate process over real DDS, fed a real CWRU outer-race record."""
import time

import numpy as np
import pytest

from realdata import cwru
from rigtest import Collector, spin_until

pytestmark = pytest.mark.integration


def cwru_de(name):
    """(drive-end x [m/s^2], motor speed [rpm]) of a CWRU record, by bearing_bag's loader."""
    x, fs, shaft_hz = cwru(name)
    assert fs == 12000.0, fs                # the blocks below are built for 12 kHz records
    return x, shaft_hz * 60.0


def block(i0, x, fs, sensor='cwru'):
    import array

    from bearing_msgs.msg import AccelerometerBlock
    m = AccelerometerBlock(sensor_id=sensor, sample_rate_hz=fs, first_sample_index=i0,
                           num_samples=x.size, channel_names=['drive_end'], channel_axes=['+y'])
    t = i0 / fs
    m.header.stamp.sec = int(t)
    m.header.stamp.nanosec = int(round((t - int(t)) * 1e9))
    m.header.frame_id = 'cwru_drive_end'
    m.data = array.array('f', x.astype(np.float32).tobytes())
    return m


def as_int(b):
    """DiagnosticStatus levels are bytes in rclpy (b'\x00'...)."""
    return b[0] if isinstance(b, (bytes, bytearray)) else int(b)


def level(st):
    return as_int(st.level)


def test_outer_race_record_gives_bpfo_gap_resets_and_stale_when_data_stops(rclpy_node, start_node):
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus

    from bearing_msgs.msg import AccelerometerBlock, FaultDetection
    x, rpm = cwru_de('12k_Drive_End_OR007@6_0_130')
    fs = 12000.0
    node = start_node('bearing_diag', 'diagnostic', '--ros-args', '-p', 'bearing:=SKF_6205_2RS',
                      '-p', f'shaft_speed_rpm:={rpm}', '-p', 'accel_topics:=[accel/cwru]',
                      '-p', 'stale_timeout_s:=1.5', '-p', 'diagnostics_period_s:=0.25',
                      '-p', 'publish_spectra:=false', '-p', 'hop_s:=0.25')
    assert node.wait_for_output('diagnosing bearing SKF_6205_2RS', 30.0), node.output()
    faults, diags = Collector(), Collector()
    rclpy_node.create_subscription(FaultDetection, 'fault_detection', faults, 200)
    rclpy_node.create_subscription(DiagnosticArray, '/diagnostics', diags, 50)
    pub = rclpy_node.create_publisher(AccelerometerBlock, 'accel/cwru', 500)
    assert spin_until(rclpy_node, lambda: pub.get_subscription_count() > 0, 20.0), node.output()
    blk = 1200                                           # 0.1 s blocks, sent at ~2.5x real time
    gap_at = 6 * 12000                                   # drop 0.5 s of data at 6 s
    i = 0
    while i + blk <= x.size:
        if i == gap_at:
            i += 6000
            continue
        pub.publish(block(i, x[i:i + blk], fs))
        i += blk
        spin_until(rclpy_node, lambda: False, 0.04)          # ~2.5x real time: no
                                                             # loss on a busy machine
    t_stop = time.monotonic()
    # STALE within stale_timeout + a diagnostics period after the data stops
    def stale():
        return any(level(s) == as_int(DiagnosticStatus.STALE) and s.name == '/diagnostic: cwru'
                   for t_rx, a in list(diags.items) if t_rx > t_stop for s in a.status)
    assert spin_until(rclpy_node, stale, 10.0), \
        [(s.name, s.level, s.message) for a in diags.msgs()[-3:] for s in a.status]
    msgs = [m for m in faults.msgs() if m.sensor_id == 'cwru']
    bpfo = [m for m in msgs if m.fault_type == 'BPFO']
    assert len(bpfo) >= 20, f'{len(bpfo)} BPFO messages; log:\n{node.output()[-3000:]}'
    assert sum(m.detected for m in bpfo) >= 0.5 * len(bpfo)
    assert not any(m.detected for m in msgs if m.fault_type == 'BPFI')
    det = [m for m in bpfo if m.detected]
    expected = 3.5848 * rpm / 60.0                       # CWRU's published BPFO multiple
    for m in det:
        assert m.expected_hz == pytest.approx(expected, rel=1e-3)
        assert -3.0 < m.error_pct < 1.0                  # slip-aware window
        assert m.shaft_speed_rad_s == pytest.approx(2 * np.pi * rpm / 60, rel=1e-9)
        assert m.channel_name == 'drive_end' and m.bearing == 'SKF_6205_2RS'
        # the reason says what the detection stands on (given speed: the search range)
        assert (m.reason.startswith('BPFO series')
                and 'declarable -3.00%..+1.00%' in m.reason), m.reason
    # the gap reset persistence: the count restarts at 1 after it, then climbs again
    counts = [m.consecutive_windows for m in bpfo]
    peak = counts.index(max(counts[:len(counts) // 2 + 5]))
    assert 1 in counts[peak:], counts
    j = counts.index(1, peak)
    assert counts[j:j + 3] == [1, 2, 3], counts
    # header stamp = first sample of the window: the gap is visible in the stamps too
    stamps = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in bpfo]
    assert stamps[j] >= gap_at / fs + 0.5 - 1e-6
    # /diagnostics: ERROR naming BPFO while the fault held, a gap reported, STALE at the end
    statuses = [s for a in diags.msgs() for s in a.status if s.name == '/diagnostic: cwru']
    levels = [level(s) for s in statuses]
    assert as_int(DiagnosticStatus.ERROR) in levels
    assert any('BPFO' in s.message for s in statuses if level(s) == as_int(DiagnosticStatus.ERROR))
    assert any('gap' in s.message for s in statuses), [s.message for s in statuses]
    assert node.alive()


def test_invalid_parameters_exit_non_zero_with_the_reason(start_node):
    bad = start_node('bearing_diag', 'diagnostic', '--ros-args', '-p', 'bearing:=SKF_6205')
    bad.proc.wait(timeout=30)
    assert bad.proc.returncode == 2
    assert "parameter 'bearing'" in bad.output() and 'SKF_6205_2RS' in bad.output()
    rng = start_node('bearing_diag', 'diagnostic', '--ros-args', '-p', 'persistence:=0')
    rng.proc.wait(timeout=30)
    assert rng.proc.returncode == 2 and 'persistence' in rng.output()


def test_speed_is_estimated_from_the_vibration_and_reported(rclpy_node, start_node):
    """No speed topic, no parameter: the node estimates the shaft speed from the 1x series."""
    from diagnostic_msgs.msg import DiagnosticArray

    from bearing_msgs.msg import AccelerometerBlock
    fs, shaft = 12000.0, 23.7                               # 1422 rpm
    rng = np.random.default_rng(0)
    t = np.arange(int(8 * fs)) / fs
    x = (sum(0.5 / h * np.cos(2 * np.pi * h * shaft * t + h) for h in range(1, 6))
         + rng.normal(0, 0.2, t.size))
    node = start_node('bearing_diag', 'diagnostic', '--ros-args', '-p', 'bearing:=SKF_6205_2RS',
                      '-p', 'accel_topics:=[accel/est]', '-p', 'diagnostics_period_s:=0.25',
                      '-p', 'publish_spectra:=false')
    assert node.wait_for_output('diagnosing bearing', 30.0), node.output()
    diags = Collector()
    rclpy_node.create_subscription(DiagnosticArray, '/diagnostics', diags, 50)
    pub = rclpy_node.create_publisher(AccelerometerBlock, 'accel/est', 500)
    assert spin_until(rclpy_node, lambda: pub.get_subscription_count() > 0, 20.0)
    for i in range(0, t.size - 1200 + 1, 1200):
        pub.publish(block(i, x[i:i + 1200], fs, sensor='est'))
        spin_until(rclpy_node, lambda: False, 0.04)          # ~2.5x real time: no
                                                             # loss on a busy machine

    def estimate():
        for a in diags.msgs()[::-1]:
            for s in a.status:
                kv = {k.key: k.value for k in s.values}
                if s.name == '/diagnostic: est' and kv.get('speed_source') == 'estimate':
                    return float(kv['speed_estimate_rpm'])
        return None
    assert spin_until(rclpy_node, lambda: estimate() is not None, 10.0), node.output()
    # 0.2 %: the harmonic-sum estimate refined on 5 harmonics of a 1.37 s window (bin 0.73 Hz)
    assert estimate() == pytest.approx(60 * shaft, rel=0.002)
    speed_status = [
        s for a in diags.msgs() for s in a.status if s.name == '/diagnostic: shaft speed']
    assert any('estimated from the vibration' in s.message for s in speed_status)


def test_parameters_load_from_a_params_file(start_node, tmp_path):
    good = tmp_path / 'diag.yaml'
    good.write_text('diagnostic:\n  ros__parameters:\n    bearing: MFPT_NICE\n    band_mode: '
                    'fixed\n    band_low_hz: 2000.0\n    band_high_hz: 5000.0\n    window_s: '
                    '2.0\n')
    ok = start_node('bearing_diag', 'diagnostic', '--ros-args', '--params-file', str(good))
    assert ok.wait_for_output('diagnosing bearing MFPT_NICE', 30.0), ok.output()
    assert 'window 2 s' in ok.output() and 'band fixed' in ok.output()
    bad = tmp_path / 'bad.yaml'
    bad.write_text('diagnostic:\n  ros__parameters:\n    band_mode: fixed\n    band_low_hz: '
                   '5000.0\n    band_high_hz: 2000.0\n')
    p = start_node('bearing_diag', 'diagnostic', '--ros-args', '--params-file', str(bad))
    p.proc.wait(timeout=30)
    assert p.proc.returncode == 2 and 'band_low_hz' in p.output()


def test_malformed_and_nan_blocks_are_reported_and_the_node_keeps_running(rclpy_node, start_node):
    from diagnostic_msgs.msg import DiagnosticArray

    from bearing_msgs.msg import AccelerometerBlock
    node = start_node('bearing_diag', 'diagnostic', '--ros-args', '-p', 'bearing:=SKF_6205_2RS',
                      '-p', 'shaft_speed_rpm:=1797.0', '-p', 'accel_topics:=[accel/bad]',
                      '-p', 'diagnostics_period_s:=0.2', '-p', 'publish_spectra:=false')
    assert node.wait_for_output('diagnosing bearing', 30.0), node.output()
    diags = Collector()
    rclpy_node.create_subscription(DiagnosticArray, '/diagnostics', diags, 100)
    pub = rclpy_node.create_publisher(AccelerometerBlock, 'accel/bad', 500)
    assert spin_until(rclpy_node, lambda: pub.get_subscription_count() > 0, 20.0)
    fs = 12000.0
    x = np.random.default_rng(1).normal(size=int(4 * fs))
    x[int(1.0 * fs)] = np.nan
    for i in range(0, x.size, 1200):
        m = block(i, x[i:i + 1200], fs, sensor='bad')
        if i == 2400:
            m.num_samples = 1000                     # data holds 1200: malformed
        pub.publish(m)
        spin_until(rclpy_node, lambda: False, 0.04)          # ~2.5x real time: no
                                                             # loss on a busy machine

    def messages():
        return [s.message for a in diags.msgs() for s in a.status if s.name == '/diagnostic: bad']
    assert spin_until(rclpy_node, lambda: any('malformed' in m for m in messages())
                      and any('NaN' in m for m in messages()), 10.0), messages()
    assert node.alive()
