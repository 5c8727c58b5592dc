"""Real-time rig with a dead speed_profile (`make bench`): are the held-speed blocks on time?

The rig runs in real time (speed_profile + simulation, separate processes); after
``BENCH_STALE_LIVE_S`` (default 5) s of stream speed_profile is stopped (SIGINT) and the
stream runs on for ``BENCH_STALE_DEAD_S`` (default 10) s on the held speed. An independent
subscriber (this process) measures, per block, arrival - (stamp + block duration).

Keys:
- ``rig_stale_hold_latency_ms``: median / p99 / max of that latency over the blocks that end
  more than 2 x ``shaft_state_timeout_s`` + 2 blocks after speed_profile stopped (the first
  stale detection waits for the timeout by design, so the blocks of that burst are late).
  Before the fix every held block was ~timeout (500 ms) late; goal: like a live stream.
- ``rig_stale_hold_late_blocks``: of those, the blocks more than one block period late
  (goal 0), and ``lost`` (index gaps, both streams; goal 0).
"""
import os
import signal
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_rig import BLOCK_S, RATES, _start, _stop  # noqa: E402

TIMEOUT_S = 0.5          # the simulation's default shaft_state_timeout_s


def run() -> dict:
    import rclpy
    from rclpy.qos import QoSProfile

    from bearing_msgs.msg import AccelerometerBlock
    live_s = float(os.environ.get('BENCH_STALE_LIVE_S', 5.0))
    dead_s = float(os.environ.get('BENCH_STALE_DEAD_S', 10.0))
    os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    ns = '/bench_rig_stale'
    rclpy.init()
    node = rclpy.create_node('bench_rig_stale_listener')
    blocks = {k: [] for k in RATES}
    for sid in RATES:
        node.create_subscription(
            AccelerometerBlock, f'{ns}/accel/{sid}',
            lambda m, sid=sid: blocks[sid].append((time.time(),
                                                   m.header.stamp.sec * 10 ** 9
                                                   + m.header.stamp.nanosec, m.first_sample_index,
                                                   m.num_samples)), QoSProfile(depth=200))
    log = tempfile.NamedTemporaryFile('w+b', prefix='bench_rig_stale_', suffix='.log',
                                      delete=False)
    sp = _start('speed_profile', ['-r', f'__ns:={ns}', '-p', 'preset:=seed_600rpm'], log)
    sim = _start('simulation', ['-r', f'__ns:={ns}', '-p', 'start_after_subscribers:=1'], log)
    t_killed = None
    try:
        deadline = time.monotonic() + 120.0 + live_s + dead_s
        while time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
            n_live = min(len(v) for v in blocks.values())
            if t_killed is None and n_live * BLOCK_S >= live_s:
                sp.send_signal(signal.SIGINT)
                t_killed = time.time()
            if t_killed is not None and time.time() - t_killed >= dead_s:
                break
            if sim.poll() is not None:
                raise RuntimeError(f'simulation exited ({sim.returncode}); log {log.name}')
    finally:
        _stop([sim, sp])
        node.destroy_node()
        rclpy.try_shutdown()
    if t_killed is None:
        raise RuntimeError(f'the rig did not stream {live_s} s; log {log.name}')
    lat, late, lost, n_held = [], 0, 0, 0
    for sid, v in blocks.items():
        arr = np.array([b[0] for b in v])
        end = np.array([b[1] for b in v]) * 1e-9 + v[0][3] / RATES[sid]
        idx = np.array([b[2] for b in v])
        lost += int((idx[-1] - idx[0]) // v[0][3] + 1 - len(set(idx.tolist())))
        held = end > t_killed + 2 * TIMEOUT_S + 2 * BLOCK_S
        d = arr[held] - end[held]
        n_held += int(held.sum())
        late += int(np.sum(d > BLOCK_S))
        lat.append(d)
    lat = np.concatenate(lat) * 1e3
    if lat.size == 0:
        raise RuntimeError(f'no held blocks received after speed_profile stopped; log {log.name}')
    return {'rig_stale_hold_latency_ms': {'median': round(float(np.median(lat)), 1),
                                          'p99': round(float(np.percentile(lat, 99)), 1),
                                          'max': round(float(lat.max()), 1), 'blocks': n_held},
            'rig_stale_hold_late_blocks': {'late': late, 'lost': lost, 'blocks': n_held,
                                           'dead_s': dead_s}}


if __name__ == '__main__':
    print(run())
