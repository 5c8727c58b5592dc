"""Rig streaming benchmarks (`make bench`): speed_profile + simulation as separate processes.

Keys:
- ``rig_stream_rtf``: sustained publish rate of both accelerometer streams at default rates in
  /clock mode (reduced model), as a multiple of real time (stream seconds received per wall
  second, between the first and the last block; the slower stream counts). Goal >= 2.
- ``rig_stream_rtf_multibody``: the same with ``model_mode:=multibody`` (the node's default model),
  over ``BENCH_RIG_MB_S`` (default 30) s of stream. Goal >= 6.
- ``rig_late_blocks``: over a real-time run of ``BENCH_RIG_SOAK_S`` seconds (default 600) at
  default rates and with the node's default model: blocks that arrived more than one block
  period after their last sample (``late``), and blocks missing from the index sequence
  (``lost``), both streams. Goal 0 and 0.
- ``rig_block_latency_ms``: median / 99th percentile / max of (arrival - end of block) [ms].
- ``rig_chain_ratio_multibody``, ``rig_chain_ratio_reduced``: the /clock rig stream's rate over
  the model's alone, the model timed as bench_model times ``sim_multibody_rtf`` /
  ``sim_reduced_rtf`` (same case, own process) right before and right after the rig run, so
  that both figures see the same machine: rig / mean(before, after). Goals >= 0.85 and >= 0.5
  (issue #23). ``rig_chain_model_alone``: per model, the model's two speeds (before, after) and
  the ratio's range over them, [rig / max, rig / min]. The ratio of the keys of two modules of
  one run (bench_model's and this one's, measured minutes apart) moves with the machine's speed
  in between: on this 2-core machine that swung by +-30 % within the hour.

Environment: BENCH_RIG_FAST_S (stream seconds of the /clock run, default 60),
BENCH_RIG_MB_S (multibody, default 30), BENCH_RIG_SOAK_S (real-time soak, default 600).
"""
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_model import _case  # noqa: E402

BLOCK_S = 0.1
RATES = {'triaxial': 25600.0, 'uniaxial': 51200.0}


def _env():
    env = dict(os.environ)
    env.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['PYTHONUNBUFFERED'] = '1'
    return env


def _start(exe, args, log):
    return subprocess.Popen([sys.executable, str(ROOT / 'tools' / 'bin' / 'rig-run'),
                             'bearing_sim', exe, '--ros-args',
                             *args], env=_env(), stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True)


def _stop(procs):
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for p in procs:
        try:
            p.wait(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=5)


def _run(ns, sp_args, sim_args, until, timeout_s):
    """Start the two nodes in namespace ``ns``, collect (arrival wall time, stamp, index, n) per
    stream until ``until(blocks)`` or ``timeout_s``; stop them."""
    import rclpy
    from rclpy.qos import QoSProfile

    from bearing_msgs.msg import AccelerometerBlock
    os.environ.update({k: v for k, v in _env().items() if k in ('ROS_DOMAIN_ID',
                                                                'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    rclpy.init()
    node = rclpy.create_node('bench_rig_listener')
    blocks = {k: [] for k in RATES}
    for sid in RATES:
        node.create_subscription(
            AccelerometerBlock, f'{ns}/accel/{sid}',
            lambda m, sid=sid: blocks[sid].append((time.time(),
                                                   m.header.stamp.sec * 10 ** 9
                                                   + m.header.stamp.nanosec, m.first_sample_index,
                                                   m.num_samples)), QoSProfile(depth=200))
    log = tempfile.NamedTemporaryFile('w+b', prefix='bench_rig_', suffix='.log', delete=False)
    procs = [_start('speed_profile', ['-r', f'__ns:={ns}', *sp_args], log),
             _start('simulation', ['-r', f'__ns:={ns}', *sim_args], log)]
    # the listener shares the two cores with the rig: on rclpy's EventsExecutor (as the nodes),
    # not the single-threaded one, which rebuilds its wait set in Python on every message
    from rclpy.experimental import EventsExecutor
    executor = EventsExecutor()
    executor.add_node(node)
    t_begin = time.monotonic()
    end = t_begin + timeout_s
    died = None
    try:
        while time.monotonic() < end and not until(blocks):
            executor.spin_once(timeout_sec=0.05)
            if any(p.poll() is not None for p in procs):
                died = [(p.args[3], p.returncode) for p in procs if p.poll() is not None]
                break
    finally:
        _stop(procs)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    log.seek(0)
    text = log.read().decode(errors='replace')
    if died and not until(blocks):
        note = (f'node(s) exited early after {time.monotonic() - t_begin:.0f} s (exe, exit '
                f'code): {died}; log {log.name}')
        print(f'[bench_rig] {note}', file=sys.stderr)
        text = 'EXITED EARLY: ' + note + '\n' + text
    return blocks, text


def _fast_rtf(mode, stream_s):
    n = int(round(stream_s / BLOCK_S))
    blocks, log = _run('/bench_rig_fast',
                       ['-p', 'use_sim_time:=true', '-p', 'preset:=seed_600rpm'],
                       ['-p', 'fast_clock:=true', '-p', 'condition:=outer_race', '-p',
                        f'model_mode:={mode}',
                        '-p', f'duration_s:={stream_s}', '-p', 'start_after_subscribers:=1'],
                       lambda b: all(len(v) >= n for v in b.values()),
                       timeout_s=120 + 200 * stream_s)
    rtf = []
    if log.startswith('EXITED EARLY'):
        raise RuntimeError(log.splitlines()[0])
    for sid, v in blocks.items():
        if len(v) < 2:
            raise RuntimeError(f'{mode}: only {len(v)} {sid} blocks received; log:\n{log[-2000:]}')
        span = v[-1][0] - v[0][0]
        rtf.append((len(v) - 1) * BLOCK_S / span)
    return round(min(rtf), 2)


def _soak(soak_s):
    blocks, log = _run('/bench_rig_rt', ['-p', 'preset:=seed_600rpm'],
                       ['-p', 'condition:=outer_race', '-p', 'start_after_subscribers:=1'],
                       lambda b: False, timeout_s=soak_s + 10.0)
    late = lost = total = 0
    lat = []
    for sid, v in blocks.items():
        if not v:
            raise RuntimeError(f'no {sid} blocks in the soak; log:\n{log[-2000:]}')
        rate = RATES[sid]
        idx = np.array([b[2] for b in v])
        n = v[0][3]
        expected = (idx[-1] - idx[0]) // n + 1
        lost += int(expected - len(set(idx.tolist())))
        if idx[0] != 0:
            lost += int(idx[0] // n)            # blocks before the first one received
        t_end = np.array([b[1] for b in v]) * 1e-9 + n / rate
        d = np.array([b[0] for b in v]) - t_end
        lat.append(d)
        late += int(np.sum(d > BLOCK_S))
        if os.environ.get('BENCH_RIG_VERBOSE'):
            print(sid, 'late blocks at',
                  [(int(i // n), round(float(x), 3)) for i, x in zip(idx, d) if x > BLOCK_S])
        total += len(v)
    lat = np.concatenate(lat) * 1e3
    if log.startswith('EXITED EARLY'):
        # a soak cut short (exit code 0 = the node got SIGINT/SIGTERM from outside) measured less
        # than its name says: no figure
        raise RuntimeError(f'the {soak_s:g} s soak was cut short after {total / 2 * BLOCK_S:.1f} '
                           f's: {log.splitlines()[0]}')
    res = {'late': late, 'lost': lost, 'blocks': total, 'soak_s': soak_s}
    return (res,
            {'median': round(float(np.median(lat)), 2),
             'p99': round(float(np.percentile(lat, 99)), 2), 'max': round(float(lat.max()), 2)})


def _model_alone_rtf(mode: str, sim_s: float) -> float:
    """The bearing model alone in its own process: bench_model's case of ``sim_{mode}_rtf``."""
    return _case(mode, 25600.0, sim_s)['rtf']


def _chain_ratio(mode: str, stream_s: float) -> dict:
    """The rig stream in /clock mode between two runs of its model alone (docstring)."""
    before = _model_alone_rtf(mode, stream_s)
    rig = _fast_rtf(mode, stream_s)
    after = _model_alone_rtf(mode, stream_s)
    return {'ratio': round(2.0 * rig / (before + after), 3),
            'range': [round(rig / max(before, after), 3), round(rig / min(before, after), 3)],
            'rig_rtf': rig, 'model_rtf': [round(before, 2), round(after, 2)]}


def run() -> dict:
    chain = {'reduced': _chain_ratio('reduced', float(os.environ.get('BENCH_RIG_FAST_S', '60'))),
             'multibody': _chain_ratio('multibody', float(os.environ.get('BENCH_RIG_MB_S', '30')))}
    out = {'rig_stream_rtf': chain['reduced']['rig_rtf'],
           'rig_stream_rtf_multibody': chain['multibody']['rig_rtf'],
           'rig_chain_ratio_reduced': chain['reduced']['ratio'],
           'rig_chain_ratio_multibody': chain['multibody']['ratio'],
           'rig_chain_model_alone': {m: {'model_rtf': c['model_rtf'], 'ratio_range': c['range']}
                                     for m, c in chain.items()}}
    late, latency = _soak(float(os.environ.get('BENCH_RIG_SOAK_S', '600')))
    out['rig_late_blocks'] = late
    out['rig_block_latency_ms'] = latency
    return out


if __name__ == '__main__':
    import json
    print(json.dumps(run(), indent=2))
