"""Benchmarks of the bag tools (`make bench`; keys merged into reports/bench.json).

- ``recorder_mb_s``: sustained BagWriter throughput [MB/s] (zstd chunks, 40 kB blocks of
  float32 noise like the rig's, in-process, no DDS).
- ``recorder_loss_10x``: messages lost by the recorder process when a publisher process
  sends the default rig streams at 10x real time over DDS (3 ch x 25.6 kHz + 2 ch x
  51.2 kHz float32 in 0.1 s blocks = 7.2 MB/s, plus shaft_state at 100 msg/s) for
  ``LOSS_WALL_S`` s; also ``recorder_published_10x`` and ``recorder_e2e_mb_s``.
- ``recorder_late_topic_ms``: how long after a topic appears the recorder has subscribed to it
  [ms], median and max over 8 topics that appear 0.23 s apart while the recorder runs
  (tests/bag_late_talker.py: 200 Hz counters, transient_local). A latched publisher's history
  covers this gap only if it holds more than the max (depth 100 at 200 Hz = 500 ms, the
  budget tests/test_bag_record.py gives its talker). Also ``recorder_late_topic_ms_max``.
- ``player_max_rate``: the highest of the rates 1, 2, 5, 10, 20, 50, 100, 200 (and the
  player's cap) at which the player plays a ``BENCH_PLAYER_BAG_S`` (default 30) s rig bag (both
  accelerometer streams at full rate) so that a subscriber in this process receives every
  message, at a rate measured from the subscriber's DDS receive times within 1 % of the
  requested one. Each rate is played once, up to the first one missed or to the player's cap
  (``player_rate_cap``: the maximum of its ``rate`` parameter, read from its refusal of a larger
  one); ``player_max_rate_limit`` says which ended the search. ``player_rates``: per rate the
  measured rate, the messages received, and the jitter [ms] (spread of arrival - bag time /
  rate; reported, not judged: on a shared machine it is the subscriber's scheduling as much as
  the player's).

Run alone: ``python tools/bench.py bag``. The load publisher is this file run as a script;
``python bench/bench_bag.py loss 600 1`` is the 10-minute run at real time (not part of
``make bench``: too long).
"""
import array
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RIG_RUN = [sys.executable, str(ROOT / 'tools' / 'bin' / 'rig-run')]
LOSS_WALL_S = 20.0
PLAYER_BAG_S = float(os.environ.get('BENCH_PLAYER_BAG_S', '30'))
RATE_TOL = 0.01          # measured rate within 1 % of the requested one
PLAYER_RATES = (1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0)
STREAMS = (('triaxial', 3, 25600.0, ['x', 'y', 'z']),
           ('uniaxial', 2, 51200.0, ['uniaxial_a', 'uniaxial_b']))


def _env():
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(101 + os.getpid() % 100)     # away from the tests' 1..100
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['PYTHONUNBUFFERED'] = '1'
    # the rig's Fast DDS profile (docs/bags.md, "No message loss"), unless one is set
    env.setdefault('FASTRTPS_DEFAULT_PROFILES_FILE',
                   str(ROOT / 'bearing_bag' / 'bearing_bag' / 'fastdds_no_loss.xml'))
    return env


def _block(sensor, ch, fs, names, k, rng):
    from bearing_msgs.msg import AccelerometerBlock
    n = int(fs * 0.1)
    m = AccelerometerBlock()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(k * 100_000_000, 10**9)
    m.header.frame_id = 'housing'
    m.sensor_id, m.sample_rate_hz = sensor, fs
    m.first_sample_index, m.num_samples = k * n, n
    m.channel_names, m.channel_axes = names, ['+z'] * ch
    m.data = array.array('f', rng.normal(0, 5, ch * n).astype(np.float32).tobytes())
    return m


def writer_throughput(total_mb: float = 200.0) -> dict:
    from rclpy.serialization import serialize_message

    from bearing_bag.writer import BagWriter
    rng = np.random.default_rng(0)
    # 200 distinct blocks (8 MB): more than zstd's window, so repeats do not flatter it.
    payloads = [serialize_message(_block('uniaxial', 2, 51200.0, ['a', 'b'], k, rng))
                for k in range(200)]
    n = int(total_mb * 1e6 / len(payloads[0]))
    with tempfile.TemporaryDirectory() as d:
        w = BagWriter(Path(d) / 'bench')
        w.add_topic('/accel/uniaxial', 'bearing_msgs/msg/AccelerometerBlock')
        t0 = time.perf_counter()
        for k in range(n):
            w.write('/accel/uniaxial', payloads[k % len(payloads)], k * 100_000_000)
        w.close()
        dt = time.perf_counter() - t0
        ratio = w.bytes_written / (n * len(payloads[0]))
    return {'recorder_mb_s': round(n * len(payloads[0]) / dt / 1e6, 1),
            'recorder_file_to_payload_ratio': round(ratio, 3)}


def _talk(seconds: float, speedup: float) -> None:
    """Publisher process: the rig streams at ``speedup`` x real time for ``seconds`` (wall)."""
    import rclpy
    from rclpy.qos import QoSProfile

    from bearing_msgs.msg import AccelerometerBlock, ShaftState
    rclpy.init()
    node = rclpy.create_node('bench_bag_talker')
    rng = np.random.default_rng(1)
    pubs = {s[0]: node.create_publisher(AccelerometerBlock, f'accel/{s[0]}', QoSProfile(depth=50))
            for s in STREAMS}
    shaft = node.create_publisher(ShaftState, 'shaft_state', QoSProfile(depth=100))
    msgs = {s[0]: _block(*s, 0, rng) for s in STREAMS}
    while any(p.get_subscription_count() == 0 for p in [*pubs.values(), shaft]):
        time.sleep(0.05)
    time.sleep(0.5)
    sent = {'accel/triaxial': 0, 'accel/uniaxial': 0, 'shaft_state': 0}
    print('start', flush=True)
    t0 = time.monotonic()
    k = 0
    period = 0.1 / speedup
    while time.monotonic() - t0 < seconds:
        due = t0 + k * period
        while time.monotonic() < due:
            time.sleep(max(0.0, min(0.002, due - time.monotonic())))
        for s in STREAMS:
            m = msgs[s[0]]
            # fresh noise in every block, so the recorder compresses real-looking data
            m.data = array.array('f', rng.standard_normal(s[1] * m.num_samples,
                                                          dtype=np.float32).tobytes())
            m.first_sample_index = k * m.num_samples
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(k * 100_000_000, 10**9)
            pubs[s[0]].publish(m)
            sent[f'accel/{s[0]}'] += 1
        st = ShaftState()
        st.speed_rad_s = 41.9
        shaft.publish(st)
        sent['shaft_state'] += 1
        k += 1
    print('stop', flush=True)
    time.sleep(1.0)
    print(json.dumps(sent), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()


def recorder_loss(seconds: float, speedup: float) -> dict:
    """Published vs recorded messages, recorder and publisher as processes over DDS."""
    from rosbags.highlevel import AnyReader
    env = _env()
    with tempfile.TemporaryDirectory() as d:
        bag = Path(d) / 'loss'
        rec = subprocess.Popen(RIG_RUN + ['bearing_bag', 'recorder', '--ros-args', '-p',
                                          f'output:={bag}'], env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True)
        try:
            import psutil
            proc = psutil.Process(rec.pid)
            talk = subprocess.Popen([sys.executable, __file__, 'talk', str(seconds), str(speedup)],
                                    env=env, stdout=subprocess.PIPE, text=True)
            # CPU of the recorder process while the streams run ('start' .. 'stop' lines)
            assert talk.stdout.readline().strip() == 'start'
            cpu0, t0 = sum(proc.cpu_times()[:2]), time.monotonic()
            assert talk.stdout.readline().strip() == 'stop'
            cpu = (sum(proc.cpu_times()[:2]) - cpu0) / (time.monotonic() - t0)
            talk_out = talk.stdout.read()
            talk.wait(timeout=30)
        finally:
            rec.send_signal(signal.SIGINT)
            out, _ = rec.communicate(timeout=60)
        sent = json.loads(talk_out.strip().splitlines()[-1])
        if rec.returncode != 0:
            raise RuntimeError(f'recorder exited with {rec.returncode}: {out[-2000:]}')
        with AnyReader([bag]) as r:
            got = {c.topic.lstrip('/'): c.msgcount for c in r.connections}
            payload = sum(len(raw) for _, _, raw in r.messages())
    lost = sum(max(0, n - got.get(t, 0)) for t, n in sent.items())
    return {'lost': lost, 'published': sum(sent.values()),
            'mb_s': round(payload / seconds / 1e6, 2), 'cpu_pct': round(100 * cpu, 1)}


def recorder_loss_10x() -> dict:
    r = recorder_loss(LOSS_WALL_S, 10.0)
    return {'recorder_loss_10x': r['lost'], 'recorder_published_10x': r['published'],
            'recorder_e2e_mb_s': r['mb_s'], 'recorder_cpu_pct_10x': r['cpu_pct']}


def _late_talker():
    """tests/bag_late_talker.py as a module (the late-topic test's talker and its log reader)."""
    import importlib.util
    spec = importlib.util.spec_from_file_location('bag_late_talker',
                                                  ROOT / 'tests' / 'bag_late_talker.py')
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def recorder_late_topic_ms(n_topics: int = 8) -> dict:
    """Appearance -> subscription delay of topics that appear while the recorder runs [ms]."""
    env = _env()
    with tempfile.TemporaryDirectory() as d:
        rec = subprocess.Popen(RIG_RUN + ['bearing_bag', 'recorder', '--ros-args', '-p',
                                          f'output:={Path(d) / "late"}'],
                               env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               text=True)
        try:
            talk = subprocess.run([sys.executable, str(ROOT / 'tests' / 'bag_late_talker.py'),
                                   str(n_topics), '0.23', '200', '400',
                                   '100'], env=env, capture_output=True, text=True, timeout=120)
        finally:
            rec.send_signal(signal.SIGINT)
            out, _ = rec.communicate(timeout=60)
    delays_s = _late_talker().subscription_delays_s(talk.stdout, out)
    if talk.returncode != 0 or len(delays_s) != n_topics:
        raise RuntimeError(f'late-topic run incomplete (talker exit {talk.returncode}): '
                           f'{len(delays_s)} of {n_topics} topics subscribed; {out[-1500:]}')
    delays = np.array(list(delays_s.values())) * 1e3
    return {'recorder_late_topic_ms': round(float(np.median(delays)), 1),
            'recorder_late_topic_ms_max': round(float(delays.max()), 1)}


def _rig_bag(path: Path, seconds: float = 5.0) -> int:
    from rclpy.serialization import serialize_message

    from bearing_bag.writer import BagWriter
    rng = np.random.default_rng(2)
    w = BagWriter(path)
    for s in STREAMS:
        w.add_topic(f'/accel/{s[0]}', 'bearing_msgs/msg/AccelerometerBlock')
    n = 0
    for k in range(int(seconds / 0.1)):
        for s in STREAMS:
            w.write(f'/accel/{s[0]}', serialize_message(_block(*s, k, rng)), k * 100_000_000)
            n += 1
    w.close()
    return n


def _play_once(bag, rate, env, node, arrivals, total):
    """Play ``bag`` at ``rate`` in a player process; the subscriber's arrivals, and the player's
    exit code and output."""
    import rclpy
    for v in arrivals.values():
        v.clear()
    p = subprocess.Popen(RIG_RUN + ['bearing_bag', 'player', str(bag), '--ros-args',
                                    '-p', f'rate:={rate}', '-p', 'clock:=false',
                                    '-p', 'wait_for_subscribers:=1', '-p', 'delay_s:=0.5'],
                         env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    while p.poll() is None:
        rclpy.spin_once(node, timeout_sec=0.01)
    end = time.monotonic() + 2.0
    while sum(len(v) for v in arrivals.values()) < total and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.01)
    return p.returncode, p.stdout.read()


def judge_rate(arrivals: dict, rate: float, block_s: float = 0.1) -> dict:
    """The rate measured at the subscriber and the jitter of the arrivals.

    Parameters
    ----------
    arrivals : dict
        topic -> arrival times [s] of its messages, in order; message i of a topic has the
        bag time ``i * block_s``.
    rate : float
        The requested rate (bag seconds per wall second).

    Returns
    -------
    dict
        ``measured``: bag seconds per wall second between the first and the last arrival of
        each topic (the slowest topic); ``jitter_ms``: the spread (max - min) of arrival -
        bag time / rate over every message [ms], i.e. how far the arrivals stray from one
        schedule at the requested rate.
    """
    measured, lag = [], []
    for t in arrivals.values():
        t = np.asarray(t, float)
        if t.size < 2:
            return {'measured': 0.0, 'jitter_ms': float('inf')}
        bag_t = np.arange(t.size) * block_s
        measured.append(bag_t[-1] / (t[-1] - t[0]))
        lag.append(t - bag_t / rate)
    lag = np.concatenate(lag)
    return {'measured': float(min(measured)), 'jitter_ms': float(1e3 * (lag.max() - lag.min()))}


def player_rate_cap(env) -> float:
    """The player's largest accepted ``rate``, from its own refusal of a larger one."""
    out = subprocess.run(RIG_RUN + ['bearing_bag', 'player', str(ROOT / 'bags' / 'cwru_OR007_6_0'),
                                    '--ros-args', '-p', 'rate:=1e9'],
                         env=env, capture_output=True, text=True, timeout=60)
    # the refusal names the range: 'allowed: LO .. HI' (bearing_common.node.declare)
    m = re.search(r'allowed: [\d.e+-]+ \.\. ([\d.e+]+)', out.stdout + out.stderr)
    if out.returncode != 2 or m is None:
        raise RuntimeError('the player did not refuse rate 1e9 with its range (exit '
                           f'{out.returncode}): {(out.stdout + out.stderr)[-800:]}')
    return float(m.group(1))


def player_max_rate() -> dict:
    """Rates 1, 2, 5, ... up to the player's cap, until the player misses one; each once."""
    import rclpy
    from rclpy.qos import QoSProfile

    from bearing_msgs.msg import AccelerometerBlock
    env = _env()
    cap = player_rate_cap(env)
    saved = {k: os.environ.get(k) for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')}
    os.environ['ROS_DOMAIN_ID'] = env['ROS_DOMAIN_ID']
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    best, detail, broke = 0.0, {}, None
    with tempfile.TemporaryDirectory() as d:
        bag = Path(d) / 'rig'
        total = _rig_bag(bag, PLAYER_BAG_S)
        rclpy.init()
        node = rclpy.create_node('bench_bag_listener')
        arrivals = {s[0]: [] for s in STREAMS}
        for s in STREAMS:
            node.create_subscription(AccelerometerBlock, f'/accel/{s[0]}',
                                     lambda _m, info, lst=arrivals[s[0]]: lst.append(
                                         info['received_timestamp'] * 1e-9),
                                     QoSProfile(depth=1000), raw=True)
        try:
            for rate in [r for r in PLAYER_RATES if r < cap] + [cap]:
                rc, out = _play_once(bag, rate, env, node, arrivals, total)
                if rc != 0:
                    raise RuntimeError(f'player exited {rc} at rate {rate:g}: {out[-800:]}')
                received = sum(len(v) for v in arrivals.values())
                j = judge_rate(arrivals, rate)
                ok = received == total and abs(j['measured'] / rate - 1) <= RATE_TOL
                detail[f'{rate:g}x'] = {'measured': round(j['measured'], 3),
                                        'jitter_ms': round(j['jitter_ms'], 1),
                                        'received': received, 'of': total, 'ok': ok}
                print(f'[bench_bag] player at {rate:g}x: {detail[f"{rate:g}x"]}', flush=True)
                if not ok:
                    broke = rate
                    break
                best = rate
        finally:
            node.destroy_node()
            rclpy.try_shutdown()
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
    limit = (f'missed at {broke:g}x' if broke is not None
             else f'the rate parameter maximum ({cap:g}x)')
    return {'player_max_rate': best, 'player_max_rate_limit': limit, 'player_rate_cap': cap,
            'player_rates': detail}


def run() -> dict:
    out = {}
    out.update(writer_throughput())
    out.update(recorder_loss_10x())
    out.update(recorder_late_topic_ms())
    out.update(player_max_rate())
    return out


if __name__ == '__main__':
    if len(sys.argv) > 1 and sys.argv[1] == 'talk':
        _talk(float(sys.argv[2]), float(sys.argv[3]))
    elif len(sys.argv) > 1 and sys.argv[1] == 'loss':     # e.g. loss 600 1: the 10-minute run
        print(json.dumps(recorder_loss(float(sys.argv[2]), float(sys.argv[3]))))
    else:
        print(json.dumps(run(), indent=1))
