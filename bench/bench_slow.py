"""The slow-machine stand-in (`make bench`): the default rig where the machine is about half as
fast.

Stand-in: one core (``taskset -c BENCH_SLOW_CORE``, default 0) shared with as many busy-loop
processes pinned there (0 to ``BENCH_SLOW_MAX_BURNERS``, default 3) as it takes for the reference
integrator, pinned there too, to run at most :data:`SLOW_RTF` (1.5x) real time: the first count
that does is the stand-in (on a quiet 2-core EPYC at 2.0 GHz, whose reference runs ~2.5x alone:
one busy loop, ~1.3x). Every process of the rig runs on that core
(the ``fleet`` launcher is started under ``taskset``, and its node processes inherit the
affinity); this process, which only measures, is not pinned and judges every block by its DDS
receive timestamp (so its own scheduling does not count, as in bench_fleet).

Keys:
- ``rig_slow_standin``: the stand-in, in words.
- ``rig_slow_standin_reference_rtf``: the stand-in's yardstick: the reference integrator
  (bench_model's case: multibody, 25.6 kHz, 600 rpm, outer-race spall, 3 s) pinned to that core
  beside the burners, in x real time, measured before the soaks (<= 1.5 by construction, unless
  the core is that slow with no burner: other load); ``rig_slow_standin_reference_rtf_after``
  the same after them (other load on a shared machine changes the stand-in while it runs).
- ``rig_late_blocks_slow``: the default deployment of one rig (``speed_profile``, ``simulation``
  with its defaults -- multibody, fast integrator -- ``diagnostic``, ``recorder``; seed 600 rpm,
  outer-race spall, as ``rig_late_blocks``) on the stand-in for ``BENCH_RIG_SOAK_S`` (600) s of
  real time: blocks that arrived more than one block period after their end (``late``), missing
  indices (``lost``), both streams. Goal 0 / 0.
- ``rig_block_latency_ms_slow``: median / p99 / max of (arrival - end of block) in that soak [ms].
- ``rig_slow_cpu_pct``: % of the core per process kind in that soak, and the simulation's last
  ``stream timing`` values (``compute_ratio``, ``compute_cpu_ratio``, its late count).
- ``fleet_late_fraction_slow_multibody``: two multibody rigs (``speed_profile`` + ``simulation``
  each, as bench_fleet's rigs) on the stand-in for ``BENCH_SLOW_FLEET_S`` (300) s: the worst rig's
  late fraction. Goal <= 0.001. With its late / lost / blocks in
  ``fleet_late_fraction_slow_multibody_detail``.
"""
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_fleet import LATE_LIMIT, RATES, _block_subscriptions, _env, _judge  # noqa: E402
from bench_foxglove import _burners, _stop_burners  # noqa: E402
from bench_model import _CASE  # noqa: E402

CORE = int(os.environ.get('BENCH_SLOW_CORE', '0'))
MAX_BURNERS = int(os.environ.get('BENCH_SLOW_MAX_BURNERS', '3'))
#: The stand-in's reference integrator runs at most this fast [x real time].
SLOW_RTF = 1.5


def _pinned_burners(n):
    procs = _burners(n)
    for p in procs:
        os.sched_setaffinity(p.pid, {CORE})
    return procs


def _reference_rtf() -> float:
    """The reference integrator pinned to the stand-in's core, beside its burners [x real time]."""
    import json
    code = _CASE.format(sim=str(ROOT / 'bearing_sim'), common=str(ROOT / 'bearing_common'),
                        mode='multibody', fs=25600.0, dur=3.0, integ='reference', max_step=None)
    out = subprocess.run(['taskset', '-c', str(CORE), sys.executable, '-c', code],
                         capture_output=True, text=True, timeout=600)
    if out.returncode != 0:
        raise RuntimeError(f'reference case on the stand-in exited {out.returncode}: '
                           f'{out.stderr[-1500:]}')
    return round(json.loads(out.stdout.strip().splitlines()[-1])['rtf'], 2)


def _yardstick(n_burners) -> float:
    burners = _pinned_burners(n_burners)
    try:
        return _reference_rtf()
    finally:
        _stop_burners(burners)


def _rig(ns, diagnostic, recorder):
    return {'namespace': ns, 'preset': 'seed_600rpm', 'condition': 'outer_race',
            'diagnostic': diagnostic, 'recorder': recorder,
            # this process is one more consumer of both accel topics: the stream waits for it too
            'parameters': {
                'simulation': {'start_after_subscribers': int(diagnostic) + int(recorder) + 1}}}


def _cpu_seconds(launcher):
    """{pid: (node kind, CPU seconds)} of the launcher's node processes."""
    import psutil
    out = {}
    try:
        kids = psutil.Process(launcher.pid).children(recursive=True)
    except psutil.Error:
        return out
    for p in kids:
        try:
            cmd = ' '.join(p.cmdline())
            kind = next((k for k in ('speed_profile', 'simulation', 'diagnostic', 'recorder')
                         if f'/{k}' in cmd),
                        None)
            if kind:
                t = p.cpu_times()
                out[p.pid] = (kind, t.user + t.system)
        except psutil.Error:
            pass
    return out


def _standin_run(rigs, diagnostic, recorder, soak_s, n_burners):
    """Run the rigs through the fleet launcher on the stand-in for ``soak_s`` [s] from the moment
    every rig streams: (blocks per rig and stream [(recv_ns, stamp_ns, index, n)], start wall
    time, CPU % of the core per node kind, last stream timing values per rig)."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import QoSProfile

    env = _env()
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    tmp = Path(tempfile.mkdtemp(prefix='bench_slow_'))
    fleet_file = tmp / 'fleet.yaml'
    fleet_file.write_text(yaml.safe_dump({'monitor': False, 'status_period_s': 0.0,
                                          'bag_dir': str(tmp / 'bags'),
                                          'rigs': [_rig(r, diagnostic, recorder) for r in rigs]}))
    rclpy.init()
    node = rclpy.create_node('bench_slow_listener')
    blocks, _ = _block_subscriptions(node, rigs)
    timing = {}

    def on_diag(a):
        for s in a.status:
            if s.name.endswith('/simulation: stream timing'):
                timing[s.name.split('/')[1]] = {kv.key: kv.value for kv in s.values}
    node.create_subscription(DiagnosticArray, '/diagnostics', on_diag, QoSProfile(depth=50))
    log = open(tmp / 'fleet.out', 'w+b')
    burners = _pinned_burners(n_burners)
    launcher = subprocess.Popen(['taskset', '-c', str(CORE), sys.executable,
                                 str(ROOT / 'tools' / 'bin' / 'rig-run'),
                                 'bearing_fleet', 'fleet', str(fleet_file), '--log-dir',
                                 str(tmp / 'logs')],
                                env=env, cwd=tmp, stdout=log, stderr=subprocess.STDOUT,
                                start_new_session=True)
    started = cpu0 = cpu1 = t_end = None
    completed = False
    deadline = time.monotonic() + 300 + soak_s
    try:
        while time.monotonic() < deadline and launcher.poll() is None:
            rclpy.spin_once(node, timeout_sec=0.05)
            if started is None and all(blocks[r][s] for r in rigs for s in RATES):
                started = time.time()
                cpu0, t_cpu0 = _cpu_seconds(launcher), time.monotonic()
                t_end = time.monotonic() + soak_s
            if t_end is not None and time.monotonic() >= t_end + 1.0:
                completed = True
                break
        died = launcher.poll()
        if cpu0 is not None:
            cpu1, t_cpu1 = _cpu_seconds(launcher), time.monotonic()
        t_stop = time.monotonic() + 3.0             # the last stream timing status
        while time.monotonic() < t_stop:
            rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        if launcher.poll() is None:
            launcher.send_signal(signal.SIGTERM)
        try:
            launcher.wait(timeout=90)
        except subprocess.TimeoutExpired:
            os.killpg(launcher.pid, signal.SIGKILL)
            launcher.wait(timeout=10)
        _stop_burners(burners)
        node.destroy_node()
        rclpy.try_shutdown()
    log.seek(0)
    text = log.read().decode(errors='replace')
    if died is not None or not completed:
        raise RuntimeError(f'{len(rigs)} rig(s) on the stand-in: the launcher exited ({died}) or '
                           'never streamed, or the soak was cut short; log '
                           f'{tmp / "fleet.out"}:\n{text[-2000:]}')
    cpu = {}
    for pid, (kind, t1) in (cpu1 or {}).items():
        if pid in cpu0:
            cpu.setdefault(kind, []).append(100 * (t1 - cpu0[pid][1]) / (t_cpu1 - t_cpu0))
    shutil.rmtree(tmp / 'bags', ignore_errors=True)
    return blocks, started, {k: round(sum(v) / len(v), 1) for k, v in cpu.items()}, timing


def _latency_ms(streams, started_wall, soak_s):
    t0 = started_wall * 1e9
    lat = [recv - (stamp + k / RATES[sid] * 1e9) for sid, v in streams.items() for recv, stamp, _,
           k in v
           if t0 <= stamp < t0 + soak_s * 1e9]
    lat = np.array(lat) * 1e-6
    return {'median': round(float(np.median(lat)), 2),
            'p99': round(float(np.percentile(lat, 99)), 2), 'max': round(float(lat.max()), 2)}


def run() -> dict:
    if shutil.which('taskset') is None:
        raise RuntimeError('taskset (util-linux) is not on PATH: the slow-machine stand-in pins '
                           'processes with it')
    if CORE not in os.sched_getaffinity(0):
        raise RuntimeError(f'BENCH_SLOW_CORE={CORE} is not a core this process may run on '
                           f'({sorted(os.sched_getaffinity(0))})')
    for n_burners in range(MAX_BURNERS + 1):
        rtf = _yardstick(n_burners)
        print(f'[bench_slow] reference integrator on core {CORE} beside {n_burners} busy loop(s): '
              f'{rtf}x real time', flush=True)
        if rtf <= SLOW_RTF:
            break
    out = {'rig_slow_standin': f'every process of the rig pinned to core {CORE} (taskset -c '
                               f'{CORE}) beside {n_burners} busy-loop process(es) pinned there',
           'rig_slow_standin_reference_rtf': rtf}
    soak = float(os.environ.get('BENCH_RIG_SOAK_S', '600'))
    blocks, started, cpu, timing = _standin_run(['bench_slow_rig'], True, True, soak, n_burners)
    _, late, lost, total = _judge(blocks, started, soak)
    out['rig_late_blocks_slow'] = {'late': late, 'lost': lost, 'blocks': total, 'soak_s': soak}
    out['rig_block_latency_ms_slow'] = _latency_ms(blocks['bench_slow_rig'], started, soak)
    t = timing.get('bench_slow_rig', {})
    out['rig_slow_cpu_pct'] = {**cpu, **{f'stream_timing_{k}': t[k]
                                         for k in ('compute_ratio', 'compute_cpu_ratio',
                                                   'late_blocks') if k in t}}
    print(f'[bench_slow] one default rig: {out["rig_late_blocks_slow"]}, latency '
          f'{out["rig_block_latency_ms_slow"]}, {out["rig_slow_cpu_pct"]}', flush=True)
    fleet_s = float(os.environ.get('BENCH_SLOW_FLEET_S', '300'))
    rigs = ['bench_slow_mb_0', 'bench_slow_mb_1']
    blocks, started, cpu, timing = _standin_run(rigs, False, False, fleet_s, n_burners)
    worst, late, lost, total = _judge(blocks, started, fleet_s)
    out['fleet_late_fraction_slow_multibody'] = round(worst, 5)
    out['fleet_late_fraction_slow_multibody_detail'] = {
        'rigs': len(rigs), 'late': late, 'lost': lost, 'blocks': total, 'soak_s': fleet_s,
        'ok': worst <= LATE_LIMIT, 'cpu_pct_per_process': cpu,
        'compute_ratio': {r: timing.get(r, {}).get('compute_ratio') for r in rigs}}
    print(f'[bench_slow] two multibody rigs: {out["fleet_late_fraction_slow_multibody_detail"]}',
          flush=True)
    out['rig_slow_standin_reference_rtf_after'] = _yardstick(n_burners)
    return out


if __name__ == '__main__':
    import json
    print(json.dumps(run(), indent=2))
