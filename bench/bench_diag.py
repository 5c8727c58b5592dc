"""Benchmarks of the diagnostics (`make bench`; keys merged into reports/bench.json).

- ``diag_rtf_node_dds``: the diagnostic node's throughput end to end, as a multiple of real
  time: the node runs as its own process (``rig-run bearing_diag diagnostic``, defaults), and
  this process replays ``BENCH_DIAG_DDS_S`` (default 60) s of the default rig streams
  (triaxial 3 ch at 25.6 kHz + uniaxial 2 ch at 51.2 kHz, 0.1 s blocks, outer-race spall at
  600 rpm, serialized ahead) and shaft_state knots at 100 Hz into it over DDS, keeping at most
  3 s of data ahead of the node's latest result so that the node never waits and its queue
  never overflows. Counted at this process' subscription to the node's ``spectrum``: data
  seconds per wall second between the first result after 10 s of data and the last (DDS
  receive times; the slower sensor). In it: DDS transport and deserialisation of ~1 MB/s of
  blocks, the executor, the analysis and the publication of every result.
  ``diag_node_dds_cpu_pct``: the node process' CPU over the same span [% of one core] (near
  100: the node is the limit; well under: it waits). Until 2026-12-25 it was taken up to the
  stream's tail window, which comes ~3 s after the rest (the stale timeout): that wait read as
  idle, 50 % instead of ~90 %.
- ``diag_rtf_node_callbacks``: the same node in this process, its subscription callbacks called
  directly with pre-built messages (no DDS, no executor), median of 5 runs.
- ``diag_rtf_pipeline``: the dsp pipeline alone (StreamDiagnoser, no messages), median of 5;
  ``diag_rtf_constant_speed``: the same with a constant speed (no order tracking).
- ``diag_latency_s``: data time from a healthy -> damaged switch at 600 rpm to the end of
  the first window in which BPFO is *detected* (persistence met) on any channel, node
  defaults (1 s -> 1.28 s window, no overlap, persistence 2), rig data from the bearing
  model; the worst case over switch times spread over one window (``diag_latency_max_s``)
  and the mean are reported too.
- ``diag_peak_rss_mb``: peak resident memory of the node process in the DDS run (psutil,
  sampled every result).
- ``diag_peers``: same data, side by side: openconmo (fast kurtogram + SES;
  Smith-Randall DRS + kurtogram + SES benchmark method), pybearing (band-pass envelope),
  rota-order (computed order tracking on the 240 -> 400 rpm ramp). For each: time [s],
  time ratio peer / ours on the like-for-like step (openconmo kurtogram+SES vs our
  kurtogram+SES; openconmo's DRS benchmark method vs our full window analysis with
  detection; pybearing's band envelope vs our SES of the same band; rota-order's
  angular resampling vs ours on the same squared envelope), the fault line found
  (strongest SES/order line near a fault frequency, relative to its local median) and
  its error to theory.

The peers are benchmark-only dependencies (requirements-bench.txt), installed into the
running venv on first use. Run alone: ``python tools/bench.py diag``.
"""
from __future__ import annotations

import array
import importlib
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'tools'))
from srcpath import add_source_paths  # noqa: E402

add_source_paths()

from bearing_bag.recordings import load_cwru  # noqa: E402
from bearing_common.catalog import load_bearing  # noqa: E402
from bearing_diag.dsp.analysis import (  # noqa: E402
    AnalysisConfig,
    SpeedInfo,
    StreamDiagnoser,
    analyze_window,
    constant_speed,
)
from bearing_diag.dsp.envelope import segment_dft  # noqa: E402
from bearing_diag.dsp.spectrum import refine_peak  # noqa: E402

REAL = ROOT.parent / 'shared' / 'data' / 'real'


# ------------------------------------------------------------------ data
def rig_streams(rpm_t, rpm, duration_s, switch_s=None, always_damaged=False, seed=3):
    """Default rig streams from the bearing model (reduced) through the rig chain.

    Returns ({sensor: (fs, (C, N) float32, channel names)}, t_shaft, angle_shaft)."""
    from bearing_sim.model import BearingModel, Defect, ModelConfig
    from bearing_sim.rig.chain import RigChain, RigConfig
    chain = RigChain(RigConfig(seed=seed))
    spall = Defect(kind='outer_race', diameter_m=2e-3, depth_m=0.2e-3)
    m = BearingModel(ModelConfig(bearing='ER16K', radial_load_n=500.0, mode='reduced',
                                 output_rate_hz=chain.cfg.model_rate_hz, seed=seed,
                                 defect=spall if always_damaged else None))
    fs_m = chain.cfg.model_rate_hz
    rpm_t, rad_s = np.asarray(rpm_t, float), np.asarray(rpm, float) * 2 * np.pi / 60
    out = {}
    nblk = int(round(duration_s / chain.cfg.block_duration_s))
    for i in range(nblk):
        t0 = i * chain.cfg.block_duration_s
        if switch_s is not None and abs(t0 - switch_s) < 1e-9:
            m.set_defect(spall)
        b = m.advance(chain.n_model, rpm_t, rad_s)
        w = np.interp(t0 + np.arange(chain.n_model) / fs_m, rpm_t, rad_s) if rad_s.size > 1 \
            else np.full(chain.n_model, rad_s[0])
        for k, v in chain.process(b.accel_m_s2, w).items():
            out.setdefault(k, []).append(v)
    streams = {s.sensor_id: (s.rate_hz, np.concatenate(out[s.sensor_id], axis=1),
                             list(s.channel_names))
               for s in chain.cfg.streams}
    # shaft angle knots as shaft_state would publish
    # them (100 Hz), exact for piecewise-linear speed
    kt = np.arange(0.0, duration_s + 0.5, 0.01)
    w = np.interp(kt, rpm_t, rad_s) if rad_s.size > 1 else np.full(kt.size, rad_s[0])
    ka = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(kt))])
    return streams, kt, ka


def cwru(name):
    """(drive-end x [m/s^2], fs [Hz], shaft_hz [Hz]) by bearing_bag's CWRU loader (fs from the file
    name)."""
    rec = load_cwru(REAL / 'cwru' / f'{name}.mat')
    x, fs = rec.channel('drive_end')
    return x, fs, rec.shaft_hz


def knots_speed(kt, ka):
    def f(t0, t1, x=None, fs=None):
        i0 = max(0, int(np.searchsorted(kt, t0)) - 2)
        i1 = min(kt.size, int(np.searchsorted(kt, t1)) + 2)
        return SpeedInfo(1.0, (kt[i0:i1], ka[i0:i1]), 'shaft_state')
    return f


# ------------------------------------------------------------------ ours
def pipeline_rtf(streams, speed, blocks=0.1, repeat=5):
    """Median of ``repeat`` runs."""
    fo = load_bearing('ER16K').fault_orders()
    dur = min(x.shape[1] / fs for fs, x, _ in streams.values())
    rtf = []
    for _ in range(repeat):
        diags = {k: StreamDiagnoser(AnalysisConfig(), fo) for k in streams}      # node defaults
        t = time.perf_counter()
        nb = int(round(dur / blocks))
        for i in range(nb):
            for k, (fs, x, ch) in streams.items():
                n = int(round(blocks * fs))
                diags[k].push(i * n, fs, ch, x[:, i * n:(i + 1) * n], i * blocks, speed)
        rtf.append(dur / (time.perf_counter() - t))
    return float(np.median(rtf))


def node_rtf(streams, kt, ka, blocks=0.1, repeat=5):
    """DiagnosticNode in-process: every block as a message through its callback, real publishers.

    Median of ``repeat`` runs, each with a fresh node; the first 2 s of each run (imports,
    first kurtograms) are not timed."""
    import os

    import rclpy

    from bearing_msgs.msg import AccelerometerBlock, ShaftState
    os.environ.setdefault('ROS_DOMAIN_ID', str(150 + os.getpid() % 80))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    from bearing_diag.diagnostic import DiagnosticNode
    rclpy.init(args=['--ros-args', '-p', 'bearing:=ER16K'])
    try:
        dur = min(x.shape[1] / fs for fs, x, _ in streams.values())
        nb = int(round(dur / blocks))
        msgs = []
        for i in range(nb):
            for k, (fs, x, ch) in streams.items():
                n = int(round(blocks * fs))
                m = AccelerometerBlock(sensor_id=k, sample_rate_hz=fs, first_sample_index=i * n,
                                       num_samples=n,
                                       channel_names=ch, channel_axes=['+x'] * len(ch))
                t0 = i * blocks
                m.header.stamp.sec, m.header.stamp.nanosec = int(t0), int(round((t0 % 1) * 1e9))
                m.data = array.array('f', np.ascontiguousarray(x[:, i * n:(i + 1) * n]).tobytes())
                msgs.append(m)
        states = []
        for t, a in zip(kt, ka):
            s = ShaftState(shaft_id='intermediate', angle_rad=float(a))
            s.header.stamp.sec, s.header.stamp.nanosec = int(t), int(round((t % 1) * 1e9))
            states.append((t, s))
        rtf = []
        for _ in range(repeat):
            node = DiagnosticNode()
            try:
                si = 0
                warm = len(msgs) // 5
                t_start = t_data0 = None
                for j, m in enumerate(msgs):
                    if j == warm:
                        t_start = time.perf_counter()
                        t_data0 = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
                    t_blk = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 + blocks
                    while si < len(states) and states[si][0] <= t_blk + 0.05:
                        node._on_shaft_state(states[si][1])
                        si += 1
                    node._on_block(m, f'/accel/{m.sensor_id}')
                rtf.append((dur - t_data0) / (time.perf_counter() - t_start))
                if not any(s.last is not None for s in node.board.sensors.values()):
                    raise RuntimeError('the in-process node analysed no window')
            finally:
                node.destroy_node()
        return float(np.median(rtf))
    finally:
        rclpy.try_shutdown()


def _block_msgs(streams, t_from, blocks=0.1):
    """Serialized AccelerometerBlock messages of ``streams``: [(data end [s], sensor, bytes)]."""
    from rclpy.serialization import serialize_message

    from bearing_msgs.msg import AccelerometerBlock
    dur = min(x.shape[1] / fs for fs, x, _ in streams.values())
    out = []
    for i in range(int(round(dur / blocks))):
        for k, (fs, x, ch) in streams.items():
            n = int(round(blocks * fs))
            m = AccelerometerBlock(sensor_id=k, sample_rate_hz=fs, first_sample_index=i * n,
                                   num_samples=n, channel_names=ch, channel_axes=['+x'] * len(ch))
            t0 = t_from + i * blocks
            m.header.stamp.sec, m.header.stamp.nanosec = int(t0), int(round((t0 % 1) * 1e9))
            m.data = array.array('f', np.ascontiguousarray(x[:, i * n:(i + 1) * n]).tobytes())
            out.append((t0 + blocks, k, serialize_message(m)))
    return out


def node_dds_rtf(streams, kt, ka, lead_s=3.0, warm_s=10.0, timeout_s=600.0):
    """The diagnostic node as its own process, fed over DDS (see the module docstring).

    Returns (data seconds per wall second, peak RSS of the node process [MB], CPU of the node
    process over the run [% of one core])."""
    import os
    import signal
    import tempfile

    import psutil
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.serialization import serialize_message

    from bearing_msgs.msg import ShaftState, Spectrum
    sys.path.insert(0, str(ROOT / 'tools'))
    from rigproc import isolated_domain_id
    t_from = 1000.0                  # data time of the first sample [s] (any epoch)
    blocks = _block_msgs(streams, t_from)
    states = []
    for t, a in zip(kt, ka):
        s = ShaftState(shaft_id='intermediate', angle_rad=float(a))
        ts = t_from + t
        s.header.stamp.sec, s.header.stamp.nanosec = int(ts), int(round((ts % 1) * 1e9))
        states.append((ts, serialize_message(s)))
    env = dict(os.environ, ROS_DOMAIN_ID=str(isolated_domain_id()),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
    saved = {k: os.environ.get(k) for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')}
    os.environ.update({k: env[k] for k in saved})
    ns = '/bench_diag_dds'
    log = tempfile.NamedTemporaryFile('w+b', prefix='bench_diag_dds_', suffix='.log', delete=False)
    proc = subprocess.Popen([sys.executable, str(ROOT / 'tools' / 'bin' / 'rig-run'),
                             'bearing_diag', 'diagnostic',
                             '--ros-args', '-r', f'__ns:={ns}', '-p', 'bearing:=ER16K'],
                            env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    rclpy.init()
    node = rclpy.create_node('bench_diag_feeder')
    results = {k: [] for k in streams}          # sensor -> [(receive time [s], data end [s])]
    qos = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE)
    from bearing_msgs.msg import AccelerometerBlock

    def on_spec(m, info):
        results.setdefault(m.sensor_id, []).append(
            (info['received_timestamp'] * 1e-9,
             m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 + m.window_duration_s))
    pubs = {k: node.create_publisher(AccelerometerBlock, f'{ns}/accel/{k}', qos) for k in streams}
    pub_speed = node.create_publisher(ShaftState, f'{ns}/shaft_state', QoSProfile(depth=4000))
    sub = node.create_subscription(Spectrum, f'{ns}/spectrum', on_spec, QoSProfile(depth=1000))
    rss = 0.0
    try:
        deadline = time.monotonic() + 120
        while not (all(p.get_subscription_count() >= 1 for p in [*pubs.values(), pub_speed])
                   and sub.get_publisher_count() >= 1):
            rclpy.spin_once(node, timeout_sec=0.05)
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f'the diagnostic node did not come up (exit {proc.poll()}); '
                                   f'log {log.name}')
        ps = psutil.Process(proc.pid)
        bi = si = n_seen = 0
        cpu = []
        t_last_result = time.monotonic()
        deadline = time.monotonic() + timeout_s
        while True:
            rclpy.spin_once(node, timeout_sec=0.0 if bi < len(blocks) else 0.05)
            done = min((v[-1][1] for v in results.values() if v), default=t_from) \
                if all(results.values()) else t_from
            while bi < len(blocks) and blocks[bi][0] <= done + lead_s:
                while si < len(states) and states[si][0] <= blocks[bi][0] + 0.1:
                    pub_speed.publish(states[si][1])
                    si += 1
                pubs[blocks[bi][1]].publish(blocks[bi][2])
                bi += 1
            n_res = sum(len(v) for v in results.values())
            if n_res != n_seen:
                n_seen, t_last_result = n_res, time.monotonic()
                try:
                    rss = max(rss, ps.memory_info().rss / 2 ** 20)
                    # on the clock of the receive timestamps (the system clock), so that the
                    # CPU is taken over the span the rate is (below)
                    cpu.append((time.time(), sum(ps.cpu_times()[:2])))
                except psutil.Error:
                    pass
            if bi == len(blocks) and time.monotonic() - t_last_result > 3.0:
                break                    # everything sent and no result for 3 s: the node is done
            if proc.poll() is not None:
                raise RuntimeError(f'the diagnostic node exited ({proc.returncode}); log '
                                   f'{log.name}')
            if time.monotonic() > deadline:
                raise RuntimeError(f'the DDS run took more than {timeout_s:g} s; log {log.name}')
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    if os.environ.get('BENCH_DIAG_VERBOSE'):
        for k, v in results.items():
            print(k, [(round(a - v[0][0], 3), round(d - t_from, 2)) for a, d in v])
    t_end = blocks[-1][0]
    rtf = []
    spans = []
    for k, v in results.items():
        # from the first result after warm_s of data to the last regular one: the stream's tail
        # window comes only once the node has seen the stream stop (stale_timeout_s of wall time)
        v = sorted(v, key=lambda r: r[1])
        v = [r for r in v if t_from + warm_s <= r[1] <= t_end - 1.0]
        if len(v) < 2:
            raise RuntimeError(f'{k}: {len(v)} results after {warm_s:g} s of data; log {log.name}')
        rtf.append((v[-1][1] - v[0][1]) / (v[-1][0] - v[0][0]))
        spans.append((v[0][0], v[-1][0]))
    # the node's CPU over the same span (not over the wait for the tail window, nor the warm-up)
    a, b = min(s[0] for s in spans), max(s[1] for s in spans)
    inside = [c for c in cpu if a - 0.005 <= c[0] <= b + 0.005]
    busy = (100 * (inside[-1][1] - inside[0][1]) / max(inside[-1][0] - inside[0][0], 1e-9)
            if len(inside) > 1 else float('nan'))
    return min(rtf), rss, busy


def latency_one(switch_s, total_s):
    streams, kt, ka = rig_streams([0.0], [600.0], total_s, switch_s=switch_s)
    fo = load_bearing('ER16K').fault_orders()
    first = {}
    for k, (fs, x, ch) in streams.items():
        d = StreamDiagnoser(AnalysisConfig(), fo)                               # node defaults
        n = int(round(0.1 * fs))
        first[k] = float('inf')
        for i in range(x.shape[1] // n):
            _, out = d.push(i * n, fs, ch, x[:, i * n:(i + 1) * n], i * 0.1, knots_speed(kt, ka))
            hit = [res.t0_s + res.n / res.fs - switch_s for res, dets in out
                   if any(dd.detected and dd.fault_type == 'BPFO' for dd in dets)]
            if hit:
                first[k] = hit[0]
                break
    return min(first.values()), first


def latency():
    """Latency for switch times spread over one window (the window phase matters)."""
    lats = []
    per = {}
    for sw in (3.0, 3.3, 3.6, 3.9):
        lat, p = latency_one(sw, sw + 6.0)
        lats.append(lat)
        per[f'switch_{sw:g}s'] = {k: round(v, 2) for k, v in p.items()}
    return lats, per


# ------------------------------------------------------------------ peers
def ensure_peers():
    try:
        for mod in ('openconmo', 'pybearing', 'rota'):
            importlib.import_module(mod)
    except ImportError:
        # constrained by the suite's own pins, so the peers never move numpy/scipy under the tests
        subprocess.check_call([sys.executable, '-m', 'pip', 'install', '-q', '-r',
                               str(ROOT / 'requirements-bench.txt'), '-c',
                               str(ROOT / 'requirements-common.txt')])
        importlib.invalidate_caches()


def strongest_fault_line(f, spec, fault_hz, tol=0.03):
    """(fault type, line frequency, error to theory) of the strongest SES line near any fault
    frequency."""
    best = (None, 0.0, 0.0, -1.0)
    for k, fh in fault_hz.items():
        if fh * (1 + tol) >= f[-1] or fh < 3 * (f[1] - f[0]):
            continue
        fp, ap = refine_peak(f, spec, fh * (1 - tol / 3), 2 / 3 * tol * fh)
        # relative to the local median, so that low-frequency lines do not win by the 1/f trend
        k0 = int(round(fp / (f[1] - f[0])))
        floor = np.median(spec[max(1, k0 - 40):k0 + 40])
        if np.isfinite(ap) and ap / floor > best[3]:
            best = (k, fp, 100 * (fp / fh - 1), ap / floor)
    return {'fault': best[0], 'line_hz': round(best[1], 3), 'error_pct': round(best[2], 3),
            'line_over_floor': round(float(best[3]), 1)}


def timed(fn, repeat=3):
    best = float('inf')
    out = None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def peers():
    ensure_peers()
    import scipy.signal
    from openconmo.benchmark_methods import benchmark_method
    from openconmo.benchmark_methods import envelope as oc_envelope
    from openconmo.kurtogram import fast_kurtogram as oc_kurtogram
    from pybearing.analysis.envelope_analysis import envelope_extraction
    from rota.angle import angular_resample
    out = {}
    skf = load_bearing('SKF_6205_2RS').fault_orders()
    cfg = AnalysisConfig()
    for rec in ('12k_Drive_End_OR007@6_0_130', '12k_Drive_End_IR007_0_105'):
        x, fs, shaft = cwru(rec)
        fh = {k: v * shaft for k, v in skf.items()}
        truth = 'BPFO' if 'OR' in rec else 'BPFI'

        def ours():
            r = analyze_window(x[None], fs, 0.0, cfg, skf, shaft)
            ev = r.evidence[0]
            k = max(ev, key=lambda j: (ev[j].evidence, ev[j].score))
            return r, k, ev[k]
        t_ours, (r, k, ev) = timed(ours)
        res = {'ours': {'time_s': round(t_ours, 4), 'fault': k if ev.evidence else None,
                        'line_hz': round(ev.lines[0].measured_hz, 3),
                        'error_pct': round(100 * (ev.lines[0].measured_hz / ev.expected_hz - 1),
                                           3),
                        'band_hz': [round(v) for v in r.band]},
               'truth': truth}

        from bearing_diag.dsp.envelope import envelope_spectrum
        from bearing_diag.dsp.kurtogram import fast_kurtogram

        def ours_kurt_ses():            # like for like with openconmo:
                                        # kurtogram + SES, no detection
            X = segment_dft(x, dtype=np.float32)
            b = fast_kurtogram(x, fs, X=X).best
            return envelope_spectrum(x, fs, b.low_hz, b.high_hz, X=X)

        def ours_ses():                 # like for like with pybearing: SES of a given band
            return envelope_spectrum(x, fs, r.band[0], r.band[1],
                                     X=segment_dft(x, dtype=np.float32))
        t_ks, (f, X) = timed(ours_kurt_ses)
        res['ours_kurtogram_ses'] = {'time_s': round(t_ks, 4), **strongest_fault_line(f, X, fh)}
        t_s, (f, X) = timed(ours_ses)
        res['ours_ses_band'] = {'time_s': round(t_s, 4), **strongest_fault_line(f, X, fh)}

        def oc_kurt_ses():
            _, _, _, fc, bw = oc_kurtogram(x.copy(), fs, nlevel=7)
            b, a = scipy.signal.butter(4, [max(1.0, fc - bw / 2), min(fs / 2 - 1, fc + bw / 2)],
                                       'bandpass', fs=fs)
            f, X = oc_envelope(scipy.signal.filtfilt(b, a, x), fs)
            return f, np.abs(X), (fc - bw / 2, fc + bw / 2)
        t, (f, X, band) = timed(oc_kurt_ses)
        res['openconmo_kurtogram_ses'] = {'time_s': round(t, 4),
                                          'ratio_to_ours': round(t / t_ks, 2),
                                          'band_hz': [round(v) for v in band],
                                          **strongest_fault_line(f, X, fh)}

        def oc_bench():
            import contextlib
            import io
            with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(
                    io.StringIO()):
                _, _, f, X = benchmark_method(x.copy(), fs)     # prints and shows progress bars
            return f, np.abs(X)
        t, (f, X) = timed(oc_bench, repeat=1)
        res['openconmo_benchmark_method'] = {'time_s': round(t, 4),
                                             'ratio_to_ours': round(t / t_ours, 2),
                                             **strongest_fault_line(f, X, fh)}

        def pb():
            env = envelope_extraction(x, int(fs), (r.band[0], r.band[1]), 'bandpass', order=4)
            e2 = env ** 2
            e2 = e2 - e2.mean()
            f = np.fft.rfftfreq(e2.size, 1 / fs)
            return f, np.abs(np.fft.rfft(e2)) * 2 / e2.size
        t, (f, X) = timed(pb)
        res['pybearing_envelope'] = {'time_s': round(t, 4), 'ratio_to_ours': round(t / t_s, 2),
                                     'band_hz': [round(v) for v in r.band],
                                     **strongest_fault_line(f, X, fh)}
        out[rec] = res
    # order tracking on the seed's ramp (240 -> 400 rpm in 9.6 s), triaxial y (load direction)
    T = 9.6
    streams, kt, ka = rig_streams([0.0, T], [240.0, 400.0], T, always_damaged=True, seed=5)
    fs, x, _ = streams['triaxial']
    y = x[1].astype(np.float64)
    er = load_bearing('ER16K').fault_orders()
    from bearing_diag.dsp.envelope import windowed_squared_envelope
    from bearing_diag.dsp.order import lowpass_decimate, order_spectrum, resample_to_angle
    band = analyze_window(y[None], fs, 0.0, cfg, er, angle_knots=(kt, ka)).band

    def ours_cot():
        r = analyze_window(y[None], fs, 0.0, AnalysisConfig(band_mode='fixed', band_low_hz=band[0],
                                                            band_high_hz=band[1]),
                           er, angle_knots=(kt, ka))
        ev = r.evidence[0]['BPFO']
        return ev.lines[0].measured_hz / r.shaft_hz
    t_ours, bpoo = timed(ours_cot)
    e_w, w2, fs_e = windowed_squared_envelope(segment_dft(y, 'boxcar'), y.size, fs, band[0],
                                              band[1], 'boxcar')
    e = e_w              # squared envelope of the whole ramp (boxcar: no window weighting)

    def rota_cot():
        t_e = np.arange(e.size) / fs_e
        rpm = 60 * np.interp(t_e, [0.0, T], [4.0, 400 / 60])
        sig = angular_resample(e, fs_e, rpm, samples_per_rev=64, max_order=20.0)
        xa = sig.x - sig.x.mean()
        o = np.fft.rfftfreq(xa.size, 1 / 64)
        s = np.abs(np.fft.rfft(xa * np.hanning(xa.size)))
        fo, _ = refine_peak(o, s, er['BPFO'] * (1 - 0.01), 0.02 * er['BPFO'])
        return fo
    t_rota, bpoo_rota = timed(rota_cot)

    def ours_cot_same_input():
        el, fs_l = lowpass_decimate(e, fs_e, 20.0 * 400 / 60 * 1.25)
        xa, _ = resample_to_angle(el, fs_l, 0.0, kt, ka, 64)
        o, s = order_spectrum(xa - xa.mean(), 64)
        fo, _ = refine_peak(o, s, er['BPFO'] * (1 - 0.01), 0.02 * er['BPFO'])
        return fo
    t_same, bpoo_same = timed(ours_cot_same_input)
    out['ramp_240_400_rpm_order_tracking'] = {
        'theory_bpoo': round(er['BPFO'], 4),
        'ours_full_pipeline': {'time_s': round(t_ours, 4), 'bpoo': round(bpoo, 4),
                               'error_pct': round(100 * (bpoo / er['BPFO'] - 1), 3)},
        'ours_cot_same_envelope': {'time_s': round(t_same, 4), 'bpoo': round(bpoo_same, 4),
                                   'error_pct': round(100 * (bpoo_same / er['BPFO'] - 1), 3)},
        'rota_order_cot_same_envelope': {'time_s': round(t_rota, 4),
                                         'ratio_to_ours': round(t_rota / t_same, 2),
                                         'bpoo': round(bpoo_rota, 4),
                                         'error_pct': round(100 * (bpoo_rota / er['BPFO'] - 1),
                                                            3)},
        'note': 'model cage slip 1 %: the true line is 1 % under theory',
    }
    return out


def run() -> dict:
    import os
    streams, kt, ka = rig_streams([0.0], [600.0], 10.0, always_damaged=True)
    rtf_node = node_rtf(streams, kt, ka)
    rtf_pipe = pipeline_rtf(streams, knots_speed(kt, ka))
    rtf_const = pipeline_rtf(streams, constant_speed(10.0))
    long_s = float(os.environ.get('BENCH_DIAG_DDS_S', '60'))
    streams, kt, ka = rig_streams([0.0], [600.0], long_s, always_damaged=True)
    rtf_dds, rss, busy = node_dds_rtf(streams, kt, ka)
    del streams
    lats, per_sensor = latency()
    return {
        'diag_rtf_node_dds': round(rtf_dds, 1),
        'diag_node_dds_cpu_pct': round(busy, 1),
        'diag_rtf_node_callbacks': round(rtf_node, 1),
        'diag_rtf_pipeline': round(rtf_pipe, 1),
        'diag_rtf_constant_speed': round(rtf_const, 1),
        'diag_latency_s': round(float(np.mean(lats)), 2),
        'diag_latency_max_s': round(float(np.max(lats)), 2),
        'diag_latency_detail_s': per_sensor,
        'diag_peak_rss_mb': round(rss, 1),
        'diag_peers': peers(),
    }


if __name__ == '__main__':
    import json
    print(json.dumps(run(), indent=2))
