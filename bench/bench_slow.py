"""The slow-machine stand-in (`make bench`): the default rig on a machine as slow as issue #23's
(the reference integrator at most 1.5x real time).

Stand-in: the machine of issue #23, a 2-core machine whose reference integrator runs at most
:data:`SLOW_RTF` (1.5x) real time. The cores ``BENCH_SLOW_CORES`` (default ``0,1``) each get
busy-loop processes pinned there, as much of them as it takes for the reference integrator,
pinned to the first of them, to run at most 1.5x: the first level of :data:`LEVELS` that does on
both of two readings is the stand-in. A level is a number of burners per core and the duty of the
last one (busy that fraction of every :data:`DUTY_PERIOD_S`, asleep the rest), so that the stand-in
lands near 1.5x instead of wherever a whole burner puts it. On this 2-core EPYC the reference runs
1.9-2.3x alone on one core, 1.4-1.5x beside a burner at duty 0.4-0.7 and 1.1x beside a whole one.
Until 2026-12-25 the stand-in was one core beside whole burners (``BENCH_SLOW_CORES=0`` and a
whole burner): 0.78-1.14x in the bench runs of that day, a machine up to twice as slow as the
1.38x one of the issue with one core instead of two (CHANGES.md has its figures). Every process
of the rig runs on those cores
(the ``fleet`` launcher is started under ``taskset``, and its node processes inherit the
affinity); this process, which only measures, is not pinned and judges every block by its DDS
receive timestamp (so its own scheduling does not count, as in bench_fleet).

Keys:
- ``rig_slow_standin``: the stand-in, in words.
- ``rig_slow_standin_reference_rtf``: the stand-in's yardstick: the reference integrator
  (bench_model's case: multibody, 25.6 kHz, 600 rpm, outer-race spall, 3 s) pinned to the first
  core beside its burners, in x real time, the faster of two readings before the soaks (<= 1.5 by
  construction, unless the core is that slow with no burner: other load);
  ``rig_slow_standin_reference_rtf_after``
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

CORES = [int(c) for c in os.environ.get('BENCH_SLOW_CORES', '0,1').split(',')]
CORE = CORES[0]
CPU_LIST = ','.join(str(c) for c in CORES)
MAX_BURNERS = int(os.environ.get('BENCH_SLOW_MAX_BURNERS', '3'))
#: The stand-in's reference integrator runs at most this fast [x real time].
SLOW_RTF = 1.5
#: A partial burner's cycle: busy for duty x this, asleep for the rest [s].
DUTY_PERIOD_S = 0.02
#: The stand-in's levels, lightest first: (burners, duty of the last one).
LEVELS = ([(0, 0.0)] + [(1, round(0.1 * i, 1)) for i in range(1, 11)]
          + [(n, 1.0) for n in range(2, MAX_BURNERS + 1)])

_PARTIAL_BURNER = '''
import time
busy, idle = {busy!r}, {idle!r}
while True:
    t = time.perf_counter()
    while time.perf_counter() - t < busy:
        pass
    time.sleep(idle)
'''


def _split(level):
    """A level as (whole busy loops per core, duty of a partial one or None)."""
    n, duty = level
    partial = n > 0 and duty < 1.0
    return (n - 1, duty) if partial else (n, None)


def _pinned_burners(level):
    """The burners of a stand-in level, pinned to each of the stand-in's cores."""
    whole, duty = _split(level)
    procs = []
    for core in CORES:
        mine = _burners(whole)
        if duty is not None:
            code = _PARTIAL_BURNER.format(busy=duty * DUTY_PERIOD_S,
                                          idle=(1 - duty) * DUTY_PERIOD_S)
            mine.append(subprocess.Popen([sys.executable, '-c', code]))
        for p in mine:
            os.sched_setaffinity(p.pid, {core})
        procs += mine
    return procs


def _describe(level):
    """A stand-in level in words."""
    whole, duty = _split(level)
    if not whole and duty is None:
        return 'no busy loop'
    parts = [f'{whole} busy-loop process(es)'] if whole else []
    if duty is not None:
        parts.append(f'one busy-loop process busy {duty:.0%} of every '
                     f'{DUTY_PERIOD_S * 1e3:.0f} ms')
    return ' and '.join(parts)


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


def _yardstick(level, readings=1) -> float:
    """The reference integrator's speed beside a level's burners: the fastest of ``readings``
    (a busy machine only ever slows a reading down) [x real time]."""
    burners = _pinned_burners(level)
    try:
        return max(_reference_rtf() for _ in range(readings))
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


def _standin_run(rigs, diagnostic, recorder, soak_s, level):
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
    burners = _pinned_burners(level)
    launcher = subprocess.Popen(['taskset', '-c', CPU_LIST, sys.executable,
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
    if not set(CORES) <= os.sched_getaffinity(0):
        raise RuntimeError(f'BENCH_SLOW_CORES={CPU_LIST} are not cores this process may run on '
                           f'({sorted(os.sched_getaffinity(0))})')
    for level in LEVELS:
        rtf = _yardstick(level, readings=2)
        print(f'[bench_slow] reference integrator on core {CORE} beside {_describe(level)}: '
              f'{rtf}x real time', flush=True)
        if rtf <= SLOW_RTF:
            break
    out = {'rig_slow_standin': f'every process of the rig pinned to core(s) {CPU_LIST} (taskset '
                               f'-c {CPU_LIST}), each core beside {_describe(level)} pinned '
                               'there',
           'rig_slow_standin_reference_rtf': rtf}
    soak = float(os.environ.get('BENCH_RIG_SOAK_S', '600'))
    blocks, started, cpu, timing = _standin_run(['bench_slow_rig'], True, True, soak, level)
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
    blocks, started, cpu, timing = _standin_run(rigs, False, False, fleet_s, level)
    worst, late, lost, total = _judge(blocks, started, fleet_s)
    out['fleet_late_fraction_slow_multibody'] = round(worst, 5)
    out['fleet_late_fraction_slow_multibody_detail'] = {
        'rigs': len(rigs), 'late': late, 'lost': lost, 'blocks': total, 'soak_s': fleet_s,
        'ok': worst <= LATE_LIMIT, 'cpu_pct_per_process': cpu,
        'compute_ratio': {r: timing.get(r, {}).get('compute_ratio') for r in rigs}}
    print(f'[bench_slow] two multibody rigs: {out["fleet_late_fraction_slow_multibody_detail"]}',
          flush=True)
    out['rig_slow_standin_reference_rtf_after'] = _yardstick(level)
    return out


if __name__ == '__main__':
    import json
    print(json.dumps(run(), indent=2))
