"""Fleet benchmarks (`make bench`): how many rigs one machine holds (docs/fleet.md).

Each rig is speed_profile + simulation in its own namespace, every node its own process
(as the ``fleet`` launcher starts them). One independent subscriber (this process) takes
every rig's ``accel/triaxial`` and ``accel/uniaxial`` and judges each block from outside:
late = received (DDS receive timestamp of the sample, so this process' own scheduling does
not count) more than one block period after the block's last sample (stamp + duration);
lost = a missing ``first_sample_index`` (the stream waits for this subscriber, so it must
see block 0 on).

Keys:
- ``fleet_rigs_realtime_reduced``: the most rigs (reduced model, real time, seed 600 rpm, outer
  race) for which every rig has <= 0.1 % late blocks and none lost over ``BENCH_FLEET_SOAK_S``
  (default 120 s) counted from the moment every rig streams; searched from
  ``BENCH_FLEET_START`` (default 6) up until a count fails, or down until one passes.
  Goal >= 4. With the late fraction and per-process CPU of each tried count.
- ``fleet_rigs_realtime_multibody``: the same with ``model_mode:=multibody`` and
  ``integrator:=BENCH_FLEET_MB_INTEGRATOR`` (default ``fast``, the integrator that passes
  ``make validate`` at 2.6x less CPU; recorded in ``fleet_rigs_realtime_multibody_integrator``).
  Goal >= 2; it depends on the multibody kernel's speed (``sim_multibody_rtf``).
- ``fleet_clock_rtf_total``: ``BENCH_FLEET_CLOCK_RIGS`` (default 2) rigs in /clock mode, each on
  its own ``/<rig>/clock``, reduced model: the sum over rigs of stream seconds per wall second.
- ``fleet_cpu_per_rig``: % of one core per process kind (simulation, speed_profile) in the
  largest passing reduced run, and the load average before it (the machine is shared).

Environment: BENCH_FLEET_SOAK_S (120), BENCH_FLEET_START (6), BENCH_FLEET_MAX (8),
BENCH_FLEET_MB_START (5; the search starts near the usual answer, so that one run takes two
soaks per model, not five), BENCH_FLEET_MB_INTEGRATOR (fast), BENCH_FLEET_CLOCK_RIGS (2),
BENCH_FLEET_CLOCK_S (30).

The speed profiles (no block before their first state) start once this process' subscriptions
have matched every simulation on their side, so no rig's first block is lost to the race between
the two sides of a DDS match (docs/rig.md).
"""
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_rig import _stop  # noqa: E402  (one way to stop bench processes)

BLOCK_S = 0.1
RATES = {'triaxial': 25600.0, 'uniaxial': 51200.0}
LATE_LIMIT = 0.001
MB_INTEGRATOR = os.environ.get('BENCH_FLEET_MB_INTEGRATOR', 'fast')


def _env():
    env = dict(os.environ)
    sys.path.insert(0, str(ROOT / 'tools'))
    from rigproc import isolated_domain_id
    env['ROS_DOMAIN_ID'] = str(isolated_domain_id())
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['PYTHONUNBUFFERED'] = '1'
    return env


ENV = None


def _start(exe, ns, args, log):
    return subprocess.Popen([sys.executable, str(ROOT / 'tools' / 'bin' / 'rig-run'),
                             'bearing_sim', exe,
                             '--ros-args', '-r', f'__ns:={ns}', *args], env=ENV, stdout=log,
                            stderr=subprocess.STDOUT, start_new_session=True)


def _cpu(procs):
    import psutil
    out = {}
    for kind, p in procs:
        try:
            pp = psutil.Process(p.pid)
            t = pp.cpu_times()          # rig-run execs the node: the process is the node
            out[p.pid] = (kind, t.user + t.system)
        except psutil.Error:
            pass
    return out


def _block_subscriptions(node, rigs):
    """Subscribe ``node`` to both accel topics of every rig (namespace, with or without its slash):
    ({rig: {stream: [(DDS receive time [ns], stamp [ns], first_sample_index, num_samples)]}},
    the subscriptions)."""
    from rclpy.qos import QoSProfile

    from bearing_msgs.msg import AccelerometerBlock
    subs = []
    blocks = {r: {s: [] for s in RATES} for r in rigs}
    for r in rigs:
        for sid in RATES:
            def cb(m, info, lst=blocks[r][sid]):
                lst.append((info['received_timestamp'],
                            m.header.stamp.sec * 10 ** 9 + m.header.stamp.nanosec,
                            m.first_sample_index, m.num_samples))
            subs.append(node.create_subscription(AccelerometerBlock,
                                                 f'/{r.strip("/")}/accel/{sid}', cb,
                                                 QoSProfile(depth=200)))
    return blocks, subs


def _fleet_run(n, mode, fast, seconds, clock_stream_s=0.0):
    """Run n rigs; return per-rig per-stream [(recv_ns, stamp_ns, index, n)], the wall time every
    rig started streaming, CPU seconds per process over the measured window, and the log."""
    import rclpy
    os.environ.update({k: ENV[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    rclpy.init()
    node = rclpy.create_node('bench_fleet_listener')
    rigs = [f'/bench_fleet_{i}' for i in range(n)]
    blocks, subs = _block_subscriptions(node, rigs)
    log = tempfile.NamedTemporaryFile('w+b', prefix='bench_fleet_', suffix='.log', delete=False)
    procs = []
    speed_cmds = []
    for r in rigs:
        sp = ['-p', 'preset:=seed_600rpm']
        sim = ['-p', 'condition:=outer_race', '-p', f'model_mode:={mode}', '-p',
               'start_after_subscribers:=1']
        if mode == 'multibody':
            sim += ['-p', f'integrator:={MB_INTEGRATOR}']
        remap = []
        if fast:
            remap = ['-r', f'/clock:={r}/clock']
            sp += ['-p', 'use_sim_time:=true']
            sim += ['-p', 'fast_clock:=true', '-p', f'duration_s:={float(clock_stream_s)}']
        procs.append(('simulation', _start('simulation', r, remap + sim, log)))
        speed_cmds.append((r, remap + sp))
    match_deadline = time.monotonic() + 300
    while not all(s.get_publisher_count() >= 1 for s in subs):
        rclpy.spin_once(node, timeout_sec=0.05)
        if time.monotonic() > match_deadline or any(p.poll() is not None for _, p in procs):
            break
    for r, args in speed_cmds:
        procs.append(('speed_profile', _start('speed_profile', r, args, log)))
    started = None
    cpu0 = cpu1 = None
    t_end = None
    deadline = time.monotonic() + 300 + seconds
    died = None
    try:
        while time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
            if any(p.poll() is not None for _, p in procs):
                died = [(k, p.returncode) for k, p in procs if p.poll() is not None]
                break
            if started is None and all(blocks[r][s] for r in rigs for s in RATES):
                started = time.time()
                cpu0, t_cpu0 = _cpu(procs), time.monotonic()
                t_end = time.monotonic() + seconds
            if fast and started is not None and all(
                    len(blocks[r][s]) >= round(clock_stream_s / BLOCK_S)
                    for r in rigs for s in RATES):
                break
            if not fast and t_end is not None and time.monotonic() >= t_end + 1.0:
                break
        if cpu0 is not None:
            cpu1, t_cpu1 = _cpu(procs), time.monotonic()
    finally:
        _stop([p for _, p in procs])
        node.destroy_node()
        rclpy.try_shutdown()
    log.seek(0)
    text = log.read().decode(errors='replace')
    if died or started is None:
        raise RuntimeError(f'{n} {mode} rigs: node(s) exited or never streamed ({died}); log '
                           f'{log.name}:\n{text[-1500:]}')
    cpu = {}
    if cpu0 and cpu1:
        for pid, (kind, t1) in cpu1.items():
            if pid in cpu0:
                cpu.setdefault(kind, []).append(100 * (t1 - cpu0[pid][1]) / (t_cpu1 - t_cpu0))
    return blocks, started, cpu


def _judge(blocks, started_wall, soak_s):
    """(worst late fraction of any rig, total late, total lost, blocks judged)."""
    worst, late, lost, total = 0.0, 0, 0, 0
    t0 = started_wall * 1e9
    for streams in blocks.values():
        r_late = r_total = 0
        for sid, v in streams.items():
            n = v[0][3]
            idx = sorted({b[2] for b in v})
            lost += (idx[-1] // n + 1) - len(idx)           # gaps from index 0 on
            for recv, stamp, _, k in v:
                if not (t0 <= stamp < t0 + soak_s * 1e9):
                    continue                                   # only the measured window
                r_total += 1
                if recv - (stamp + k / RATES[sid] * 1e9) > BLOCK_S * 1e9:
                    r_late += 1
        late += r_late
        total += r_total
        worst = max(worst, r_late / max(r_total, 1))
    return worst, late, lost, total


def _realtime(n, mode, soak_s):
    load = os.getloadavg()[0]
    blocks, started, cpu = _fleet_run(n, mode, False, soak_s)
    worst, late, lost, total = _judge(blocks, started, soak_s)
    res = {'rigs': n, 'ok': worst <= LATE_LIMIT and lost == 0, 'late': late, 'lost': lost,
           'blocks': total,
           'worst_rig_late_pct': round(100 * worst, 3), 'load_before': round(load, 2),
           'cpu_pct_per_process': {k: round(sum(v) / len(v), 1) for k, v in cpu.items()}}
    print(f'[bench_fleet] {mode} x{n}: {res}', flush=True)
    return res


def _max_rigs(mode, start, soak_s, top):
    tried = {}
    n = start
    r = _realtime(n, mode, soak_s)
    tried[n] = r
    if r['ok']:
        while n < top:
            n += 1
            r = _realtime(n, mode, soak_s)
            tried[n] = r
            if not r['ok']:
                break
    else:
        while n > 1:
            n -= 1
            r = _realtime(n, mode, soak_s)
            tried[n] = r
            if r['ok']:
                break
    best = max([k for k, v in tried.items() if v['ok']], default=0)
    return best, tried


def _clock_rtf_total(n, stream_s):
    blocks, started, cpu = _fleet_run(n, 'reduced', True, 0.0, clock_stream_s=stream_s)
    total = 0.0
    for streams in blocks.values():
        rtf = []
        for v in streams.values():
            span = (v[-1][0] - v[0][0]) * 1e-9
            rtf.append((len(v) - 1) * BLOCK_S / span)
        total += min(rtf)
    return round(total, 2), {k: round(sum(v) / len(v), 1) for k, v in cpu.items()}


def run() -> dict:
    global ENV
    ENV = _env()
    soak = float(os.environ.get('BENCH_FLEET_SOAK_S', '120'))
    top = int(os.environ.get('BENCH_FLEET_MAX', '8'))
    out = {}
    best, tried = _max_rigs('reduced', int(os.environ.get('BENCH_FLEET_START', '6')), soak, top)
    out['fleet_rigs_realtime_reduced'] = best
    out['fleet_rigs_realtime_reduced_runs'] = {str(k): {kk: vv for kk,
                                                        vv in v.items() if kk != 'rigs'}
                                               for k, v in sorted(tried.items())}
    ok = [v for v in tried.values() if v['ok'] and v['rigs'] == best]
    if ok:
        out['fleet_cpu_per_rig'] = {**ok[0]['cpu_pct_per_process'],
                                    'load_before': ok[0]['load_before']}
    best, tried = _max_rigs('multibody', int(os.environ.get('BENCH_FLEET_MB_START', '5')), soak,
                            top)
    out['fleet_rigs_realtime_multibody'] = best
    out['fleet_rigs_realtime_multibody_integrator'] = MB_INTEGRATOR
    out['fleet_rigs_realtime_multibody_runs'] = {str(k): {kk: vv for kk,
                                                          vv in v.items() if kk != 'rigs'}
                                                 for k, v in sorted(tried.items())}
    rtf, cpu = _clock_rtf_total(int(os.environ.get('BENCH_FLEET_CLOCK_RIGS', '2')),
                                float(os.environ.get('BENCH_FLEET_CLOCK_S', '30')))
    out['fleet_clock_rtf_total'] = rtf
    out['fleet_clock_cpu_pct_per_process'] = cpu
    return out


if __name__ == '__main__':
    import json
    print(json.dumps(run(), indent=2))
