"""bearing_diag.dsp.analysis: stream bookkeeping and the window pipeline on closed-form signals."""

import numpy as np
import pytest
from scipy.signal import iirpeak, lfilter

from bearing_common.catalog import load_bearing
from bearing_diag.dsp.analysis import (
    MIN_WINDOW,
    AnalysisConfig,
    StreamBuffer,
    StreamDiagnoser,
    analyze_window,
    constant_speed,
    diagnose_recording,
    plan_windows,
    tacholess_speed,
    window_samples,
)
from bearing_diag.dsp.order import angle_from_pulses
from bearing_diag.dsp.speed import TachoLessSpeed

ER16K = load_bearing('ER16K').fault_orders()


def test_windows_follow_the_hop_and_carry_the_time_of_their_first_sample():
    sb = StreamBuffer(4096, 1024)
    fs, t_start = 1000.0, 12.5
    starts, t0s = [], []
    for i in range(0, 10000, 700):
        ev, wins = sb.push(i, fs, ['a', 'b'], np.vstack([np.arange(i, i + 700)] * 2),
                           t_start + i / fs)
        assert not ev
        for x, idx, t0 in wins:
            # exact samples, in order
            np.testing.assert_array_equal(x[0], np.arange(idx, idx + 4096))
            starts.append(idx)
            t0s.append(t0)
    assert starts == list(range(0, 10500 - 4096 + 1, 1024))          # 0, 1024, ..., 6144
    np.testing.assert_allclose(t0s, [t_start + s / fs for s in starts], atol=1e-12)


def test_gap_and_repeat_are_reported_and_reset_the_window():
    sb = StreamBuffer(1024, 512)
    blk = np.zeros((1, 256))
    for i in range(0, 2048, 256):
        sb.push(i, 100.0, ['a'], blk, i / 100.0)
    ev, wins = sb.push(2048 + 100, 100.0, ['a'], blk, 21.48)           # 100 samples lost
    assert [e.kind for e in ev] == ['gap'] and '100 samples missing' in ev[0].message
    assert wins == []                                                  # never stitched
    got = []
    for i in range(2148 + 256, 2148 + 4 * 256, 256):
        got += sb.push(i, 100.0, ['a'], blk, i / 100.0)[1]
    assert [w[1] for w in got] == [2148]                               # restarts at the new index
    ev, _ = sb.push(2148, 100.0, ['a'], blk, 21.48)                    # repeated block
    assert [e.kind for e in ev] == ['overlap']
    ev, _ = sb.push(10 ** 6, 200.0, ['a'], blk, 0.0)                   # rate change
    assert 'format' in [e.kind for e in ev]


def impacts_at_order(fs, t, theta, order, fr=3000.0, q=8.0, seed=0):
    """Impacts each time the shaft angle crosses a multiple of 2 pi / order, ringing at fr."""
    k = np.floor(theta * order / (2 * np.pi))
    x = np.zeros(t.size)
    x[1:][np.diff(k) > 0] = 1.0
    y = lfilter(*iirpeak(fr, q, fs=fs), x)
    return y / y.std() + np.random.default_rng(seed).normal(0, 0.5, t.size)


def test_outer_race_order_on_a_speed_ramp_is_found_within_half_a_percent():
    # 240 -> 400 rpm over the window (the seed's ramp), tachometer once per rev.
    fs = 12800.0
    n = window_samples(10.0, fs)                       # 131072 samples = 10.24 s
    t = np.arange(n) / fs
    f0, f1 = 4.0, 400 / 60
    a = (f1 - f0) / (n / fs)
    theta = 2 * np.pi * (f0 * t + 0.5 * a * t * t)
    x = impacts_at_order(fs, t, theta, ER16K['BPFO'])
    k = np.arange(1, int(theta[-1] / (2 * np.pi)) + 2)
    pulses = (-f0 + np.sqrt(f0 * f0 + 2 * a * k)) / a
    knots = angle_from_pulses(pulses, 1, 1)
    knots = (np.r_[0.0, knots[0]], np.r_[0.0, knots[1]])
    res = analyze_window(x[None], fs, 0.0, AnalysisConfig(band_mode='fixed', band_low_hz=2000.0,
                         band_high_hz=4000.0), ER16K, angle_knots=knots)
    assert res.domain == 'order'
    assert res.shaft_hz == pytest.approx((f0 + f1) / 2, rel=1e-3)
    ev = res.evidence[0]
    assert ev['BPFO'].evidence and not ev['BPFI'].evidence
    bpoo = ev['BPFO'].measured_hz / res.shaft_hz
    assert bpoo == pytest.approx(ER16K['BPFO'], rel=0.005)
    # searched in orders, reported in both units, set once (no rescaling after the search)
    assert ev['BPFO'].expected_order == pytest.approx(ER16K['BPFO'], rel=1e-12)
    assert ev['BPFO'].expected_hz == pytest.approx(ER16K['BPFO'] * res.shaft_hz, rel=1e-12)
    assert ev['BPFO'].measured_order == pytest.approx(bpoo, rel=1e-9)
    assert ev['BPFO'].lines[1].expected_order == pytest.approx(2 * ER16K['BPFO'], rel=1e-12)
    # Without order tracking (constant mean speed assumed) the ramp smears the line away.
    res_hz = analyze_window(x[None], fs, 0.0, AnalysisConfig(band_mode='fixed', band_low_hz=2000.0,
                            band_high_hz=4000.0), ER16K, shaft_hz=res.shaft_hz)
    assert not res_hz.evidence[0]['BPFO'].evidence
    assert res_hz.evidence[0]['BPFO'].expected_order == pytest.approx(ER16K['BPFO'], rel=1e-12)
    assert res_hz.evidence[0]['BPFO'].expected_hz == pytest.approx(ER16K['BPFO'] * res.shaft_hz,
                                                                   rel=1e-12)
    # order track of BPFO present and far above the 1x track of this pure-impact signal
    assert res.order_tracks['BPFO'][0] == pytest.approx(ER16K['BPFO'])


def test_diagnoser_reports_bpfo_after_persistence_and_resets_on_gap():
    fs = 25600.0
    shaft = 10.0                                       # 600 rpm
    T = 6.0
    t = np.arange(int(T * fs)) / fs
    x = impacts_at_order(fs, t, 2 * np.pi * shaft * t, ER16K['BPFO'], fr=5000.0)
    d = StreamDiagnoser(AnalysisConfig(), ER16K, hop_s=0.25)
    states, events = [], []
    blk = 2560
    for i in range(0, t.size, blk):
        j = i + (blk if i >= 3 * fs else 0)            # a 0.1 s gap at 3 s
        if j + blk > t.size:
            break
        ev, out = d.push(j, fs, ['x'], x[None, j:j + blk], j / fs, constant_speed(shaft))
        events += ev
        for _res, dets in out:
            states.append({dd.fault_type: (dd.detected, dd.consecutive_windows) for dd in dets})
    assert [e.kind for e in events] == ['gap']
    counts = [s['BPFO'][1] for s in states]
    assert counts[:3] == [1, 2, 3]
    assert not states[0]['BPFO'][0] and states[1]['BPFO'][0]            # persistence 2 (default)
    assert not any(s['BPFI'][0] for s in states)
    # after the gap the count starts again from 1
    assert 1 in counts[3:] and counts[counts.index(1, 3):][:3] == [1, 2, 3]


def test_unknown_channel_selection_names_the_channels():
    d = StreamDiagnoser(AnalysisConfig(), ER16K, hop_s=0.5, channels=['drive_end'])
    with pytest.raises(ValueError, match=r"\['x', 'y'\]"):
        d.push(0, 1000.0, ['x', 'y'], np.zeros((2, 100)), 0.0, constant_speed(10.0))


def test_invalid_config_is_rejected():
    with pytest.raises(ValueError, match='band_mode'):
        AnalysisConfig(band_mode='magic').validate()
    with pytest.raises(ValueError, match='band_low_hz'):
        AnalysisConfig(band_mode='fixed', band_low_hz=5.0, band_high_hz=1.0).validate()


def test_nan_window_is_skipped_reported_and_resets_persistence():
    d = StreamDiagnoser(AnalysisConfig(window_s=1.0), ER16K, hop_s=0.5)
    fs = 2048.0
    x = np.random.default_rng(0).normal(size=(1, int(4 * fs)))
    x[0, int(2.2 * fs)] = np.nan
    kinds, analysed = [], []
    for i in range(0, x.shape[1], 512):
        ev, out = d.push(i, fs, ['x'], x[:, i:i + 512], i / fs, constant_speed(10.0))
        kinds += [e.kind for e in ev]
        analysed += [res.t0_s for res, _ in out]
    assert 'nonfinite' in kinds
    # windows [1.5, 2.5) and [2.0, 3.0) hold the NaN: not analysed, the others are
    assert analysed == [0.0, 0.5, 1.0, 2.5, 3.0]


def test_new_evidence_is_confirmed_half_a_window_later():
    # Noise, then an outer-race impact train from 4 s on: the first window with evidence is
    # followed by one starting n/2 later (not n), which confirms the fault (persistence 2).
    fs, shaft = 25600.0, 10.0
    t = np.arange(int(9 * fs)) / fs
    imp = impacts_at_order(fs, t, 2 * np.pi * shaft * t, ER16K['BPFO'], fr=5000.0)
    x = np.where(t >= 4.0, imp, np.random.default_rng(3).normal(0, 0.5, t.size))[None]
    starts = {}
    for confirm in (True, False):
        d = StreamDiagnoser(AnalysisConfig(), ER16K, confirm_early=confirm, overlap=0.0)
        n = None
        seq = []
        for i in range(0, t.size - 2560 + 1, 2560):
            for res, dets in d.push(i, fs, ['x'], x[:, i:i + 2560], i / fs,
                                    constant_speed(shaft))[1]:
                n = res.n
                bp = [dd for dd in dets if dd.fault_type == 'BPFO'][0]
                seq.append((int(round(res.t0_s * fs)), bp.consecutive_windows, bp.detected))
        starts[confirm] = seq
    first = next(i for i, s in enumerate(starts[True]) if s[1] == 1)
    s0, s1 = starts[True][first], starts[True][first + 1]
    assert s1[0] - s0[0] == n // 2 and s1[2]                 # confirmed half a window later
    j = next(i for i, s in enumerate(starts[False]) if s[1] == 1)
    assert starts[False][j + 1][0] - starts[False][j][0] == n  # without: a full hop
    # the detection comes n/2 samples earlier in data time
    det_t = lambda seq: next(s[0] for s in seq if s[2]) + n     # noqa: E731
    assert det_t(starts[False]) - det_t(starts[True]) == n // 2


def test_auto_overlap_keeps_the_rig_streams_unoverlapped_and_overlaps_slow_ones():
    from bearing_diag.dsp.analysis import auto_overlap
    assert auto_overlap(3, 25600.0) == 0.0 and auto_overlap(2, 51200.0) == 0.0     # the rig
    assert auto_overlap(1, 12000.0) == 0.75                                         # CWRU 12k
    assert auto_overlap(1, 24000.0) == pytest.approx(0.5)
    d = StreamDiagnoser(AnalysisConfig(), ER16K)                                    # overlap auto
    d.push(0, 12000.0, ['de'], np.zeros((1, 1200)), 0.0, constant_speed(30.0))
    assert d.buffer.hop == d.buffer.n // 4


def test_sample_rate_change_is_reported_by_the_diagnoser():
    d = StreamDiagnoser(AnalysisConfig(), ER16K)
    d.push(0, 12000.0, ['de'], np.zeros((1, 1200)), 0.0, constant_speed(30.0))
    ev, _ = d.push(1200, 24000.0, ['de'], np.zeros((1, 2400)), 0.1, constant_speed(30.0))
    assert [e.kind for e in ev] == ['format'] and '12000 -> 24000' in ev[0].message


def _am_window(mod_orders, fs=51200.0, n=65536, shaft_hz=10.0, carrier_hz=16000.0):
    """A carrier whose squared envelope is 1 + sum of cosines at ``mod_orders`` x shaft_hz."""
    t = np.arange(n) / fs
    env = 1.0 + sum(0.3 * np.cos(2 * np.pi * o * shaft_hz * t) for o in mod_orders)
    return (np.sqrt(env) * np.cos(2 * np.pi * carrier_hz * t))[None], fs, n


def test_envelope_order_spectrum_has_no_interpolation_images():
    """Computed order tracking of a squared envelope with one line at 21.47 orders (6 x BPFO
    of the ER16K at 600 rpm) must show that line and nothing else. Resampling an envelope
    decimated to 80 samples/rev onto 64 samples/rev by linear interpolation mixed every line o
    to |o - 16| (the interpolation weights repeat 16 times per rev), with the linear
    interpolator's image gain sinc^2(1 - f/fs) / sinc^2(f/fs) = 0.13 at f/fs = 0.27: a line at
    5.47 orders, on top of BPFI (5.43), 13 % of the true one. An ideal resampler has no image;
    tolerance: 0.2 % of the true line (the residual of the oversampled interpolation is
    sinc^2(31/32) = 0.1 %)."""
    o_line = 6 * ER16K['BPFO']
    x, fs, n = _am_window([o_line])
    t0 = 0.0
    kt = np.array([-0.1, n / fs + 0.1])
    res = analyze_window(x, fs, t0, AnalysisConfig(band_mode='fixed', band_low_hz=12800.0,
                                                   band_high_hz=19200.0), ER16K, 10.0,
                         (kt, 2 * np.pi * 10.0 * kt))
    o, s = res.env_orders, res.env_order_amplitude[0]
    do = o[1] - o[0]
    true = s[np.abs(o - o_line) <= 3 * do].max()
    assert true == pytest.approx(0.3, rel=0.05)       # the line, amplitude-correct
                                                      # (hann^2 scalloping < 5 %)
    elsewhere = (np.abs(o - o_line) > 4 * do) & (o > 4 * do)
    assert s[elsewhere].max() < 2e-3 * true


def test_outer_race_impacts_in_the_order_domain_are_not_reported_as_bpfi():
    """Outer-race impacts with strong envelope harmonics (a 3 ms-decaying 16 kHz resonance
    struck at BPFO, as the multibody model's 2 mm spall at 600 rpm), analysed with a shaft
    angle (order domain, as the node does with shaft_state): BPFO holds, BPFI must not
    (the interpolation image of 6 x BPFO at 5.47 orders gave BPFI evidence before)."""
    fs, n, shaft_hz = 51200.0, 65536, 10.0
    t = np.arange(n) / fs
    bpfo_hz = ER16K['BPFO'] * shaft_hz
    x = np.zeros(n)
    for ti in np.arange(0.0, n / fs, 1.0 / bpfo_hz):
        k = int(round(ti * fs))
        tt = t[k:] - t[k]
        x[k:] += np.exp(-tt / 3e-4) * np.sin(2 * np.pi * 16000.0 * tt)
    x += np.random.default_rng(3).normal(0.0, 0.02, n)
    kt = np.array([-0.1, n / fs + 0.1])
    res = analyze_window(x[None], fs, 0.0, AnalysisConfig(band_mode='fixed', band_low_hz=12800.0,
                                                          band_high_hz=19200.0), ER16K, shaft_hz,
                         (kt, 2 * np.pi * shaft_hz * kt))
    assert res.domain == 'order'
    ev = res.evidence[0]
    assert ev['BPFO'].evidence
    assert not ev['BPFI'].evidence and not ev['BPFI'].fundamental.found


def test_order_spectrum_has_no_interpolation_images():
    """A gear-mesh-like tone at 40 orders (order_max) and a 1x line: the order spectrum shows
    both at their amplitude and nothing else. Linear interpolation from a signal low-passed and
    decimated to 160 samples/rev onto 128 left an image of the 40-order tone at 8 orders with
    the gain sinc^2(0.75) / sinc^2(0.25) = 0.18. Tolerance: 0.2 % of the tone (oversampled
    interpolation residual sinc^2(31/32) = 0.1 %); amplitudes within 2 % (the record in angle
    has floor(12.8 revs x 128) samples, so the lines sit up to 0.1 bin off: hann scalloping
    <= 0.7 %; the linear interpolator's pass band loses 1 - sinc^2(1/64) = 0.1 %; before the
    fix the 40-order tone came out at 0.72)."""
    fs, n, shaft_hz = 25600.0, 32768, 10.0
    t = np.arange(n) / fs
    revs = n / fs * shaft_hz                      # 12.8 revs: orders 40 and 1 on exact bins
    o_tone = round(40.0 * revs) / revs
    x = np.cos(2 * np.pi * o_tone * shaft_hz * t) + 0.1 * np.cos(2 * np.pi * 1.25 * shaft_hz * t)
    kt = np.array([-0.1, n / fs + 0.1])
    res = analyze_window(x[None], fs, 0.0, AnalysisConfig(), None, 0.0,
                         (kt, 2 * np.pi * shaft_hz * kt))
    o, a = res.orders, res.order_amplitude[0]
    do = o[1] - o[0]
    assert a[np.argmin(np.abs(o - o_tone))] == pytest.approx(1.0, rel=0.02)
    assert a[np.argmin(np.abs(o - 1.25))] == pytest.approx(0.1, rel=0.02)
    # beyond the hann leakage of a line 0.1 bin off its bin (at 5.1 bins: 0.08 %)
    away = (np.abs(o - o_tone) > 5 * do) & (np.abs(o - 1.25) > 5 * do)
    assert a[away].max() < 2e-3


# ---------------------------------------------------------------- end of stream, short records
def _impacts(fs, T, shaft=10.0, seed=0):
    t = np.arange(int(T * fs)) / fs
    return impacts_at_order(fs, t, 2 * np.pi * shaft * t, ER16K['BPFO'], fr=5000.0, seed=seed)


def test_flush_analyses_the_last_window_ending_at_the_last_sample():
    fs, T = 25600.0, 2.0                      # n = 32768 (1.28 s), hop 0.5 s: windows at 0, 0.5 s
    x = _impacts(fs, T)
    d = StreamDiagnoser(AnalysisConfig(), ER16K, hop_s=0.5, confirm_early=False)
    starts = []
    for i in range(0, x.size, 2560):
        _, out = d.push(i, fs, ['x'], x[None, i:i + 2560], i / fs, constant_speed(10.0))
        starts += [r.t0_s for r, _ in out]
    assert starts == pytest.approx([0.0, 0.5])            # 0.5 s + 1.28 s <= 2.0
                                                          # s < 1.0 s + 1.28 s
    ev, out = d.flush(constant_speed(10.0))
    assert [e.kind for e in ev] == ['tail'] and len(out) == 1
    res = out[0][0]
    assert res.n == 32768 and res.t0_s == pytest.approx((x.size - 32768) / fs)
    assert any(dd.fault_type == 'BPFO' and dd.evidence.evidence for dd in out[0][1])
    assert d.flush(constant_speed(10.0)) == ([], [])       # nothing new: nothing analysed twice


def test_flush_after_a_window_that_ended_at_the_last_sample_analyses_nothing():
    fs = 25600.0
    n = window_samples(1.0, fs)
    x = _impacts(fs, n / fs)
    d = StreamDiagnoser(AnalysisConfig(), ER16K, hop_s=0.5)
    _, out = d.push(0, fs, ['x'], x[None], 0.0, constant_speed(10.0))
    assert len(out) == 1
    assert d.flush(constant_speed(10.0)) == ([], [])


def test_record_shorter_than_the_window_is_analysed_at_flush_with_a_shorter_window():
    """IMS-like: 1.024 s at 20 kHz (20 480 samples) with a 1 s window (32 768 samples):
    push never analyses it; flush analyses its last 16 384 samples and says so."""
    fs = 20000.0
    x = _impacts(fs, 1.024)
    d = StreamDiagnoser(AnalysisConfig(), ER16K)
    _, out = d.push(0, fs, ['x'], x[None], 0.0, constant_speed(10.0))
    assert out == []
    ev, out = d.flush(constant_speed(10.0))
    assert ([e.kind for e in ev] == ['short'] and '16384 samples' in ev[0].message
            and '32768' in ev[0].message)
    res, dets = out[0]
    assert res.n == 16384 and res.t0_s == pytest.approx((20480 - 16384) / fs)
    assert any(dd.fault_type == 'BPFO' and dd.evidence.evidence for dd in dets)


def test_stream_too_short_for_any_window_is_reported_not_analysed():
    d = StreamDiagnoser(AnalysisConfig(), ER16K)
    d.push(0, 20000.0, ['x'], np.zeros((1, MIN_WINDOW - 1)), 0.0, constant_speed(10.0))
    ev, out = d.flush(constant_speed(10.0))
    assert out == [] and [e.kind for e in ev] == ['short'] and 'not analysed' in ev[0].message


def test_plan_windows_gives_short_records_enough_windows():
    # MFPT: 3 s at 48 828 Hz -> the 1 s window (65 536) stays; the smallest overlap giving
    # 3 windows: hop (146 484 - 65 536) // 2 = 40 474 (overlap 0.38)
    p = plan_windows(146484, 48828.0, 1.0, min_windows=3)
    assert (p.n, p.hop, p.windows) == (65536, 40474, 3) and p.note == ''
    assert 1 + (146484 - p.n) // p.hop == p.windows
    # IMS: 1.024 s at 20 kHz -> 8 192 samples, 3 windows, and the plan says why
    p = plan_windows(20480, 20000.0, 1.0, min_windows=3)
    assert p.n == 8192 and p.windows >= 3 and 'shortened from 32768 to 8192' in p.note
    assert p.window_s == pytest.approx(8192 / 20000.0) and window_samples(p.window_s,
                                                                          20000.0) == 8192
    # a long record keeps the requested window and overlap
    p = plan_windows(120000, 12000.0, 1.0, overlap=0.0, min_windows=3)
    assert (p.n, p.hop, p.overlap) == (16384, 16384, 0.0)
    with pytest.raises(ValueError, match='shorter than the shortest analysis window'):
        plan_windows(MIN_WINDOW - 1, 20000.0)


def test_planned_short_record_gets_a_detection():
    """A 3 s record at the node's defaults (no overlap at 48.8 kHz) has 2 windows; with
    persistence 2 a fault is detected once at most. With plan_windows it gets 3."""
    fs = 48828.0
    x = _impacts(fs, 3.0, shaft=25.0)
    p = plan_windows(x.size, fs, 1.0, min_windows=3)
    cfg = AnalysisConfig(window_s=p.window_s)
    out = diagnose_recording(x, fs, ER16K, 25.0, cfg, hop_s=p.hop / fs)
    assert len(out) == 3
    assert sum(any(dd.detected for dd in dets if dd.fault_type == 'BPFO') for _, dets in out) == 2


def test_tacholess_callback_pauses_the_fault_search_while_uncertain():
    """White noise gives no shaft series: the window gets shaft_hz 0 (no fault search) and
    carries the tracker's 'uncertain' result for the status."""
    rng = np.random.default_rng(2)
    x = rng.normal(0, 1, (1, 3 * 16384))
    d = StreamDiagnoser(AnalysisConfig(), ER16K)
    _, out = d.push(0, 12000.0, ['x'], x, 0.0, tacholess_speed(TachoLessSpeed(1.0, 40.0, ER16K)))
    assert out
    for res, dets in out:
        assert res.speed.source == 'estimate' and res.speed.shaft_hz == 0.0
        assert res.speed.estimate.state == 'uncertain' and dets == [] and res.evidence == []
