"""bearing_diag.dsp.speed: tacho-less shaft speed from a harmonic series (synthetic signals;
the real recordings: tests/test_diag_real_speed.py, a cross-package test)."""
import numpy as np
import pytest

from bearing_common.catalog import load_bearing
from bearing_diag.dsp.spectrum import amplitude_spectrum
from bearing_diag.dsp.speed import (
    TachoLessSpeed,
    estimate_shaft_hz,
    explained_share,
    harmonic_comb,
    log_whitened,
)


@pytest.mark.parametrize('shaft_hz', [7.31, 23.7, 41.05])
def test_harmonic_series_gives_its_fundamental(shaft_hz):
    # 1x..5x with decaying amplitudes, a strong non-harmonic resonance, noise.
    rng = np.random.default_rng(4)
    fs, n = 2048.0, 16384
    t = np.arange(n) / fs
    x = sum(1.0 / h * np.cos(2 * np.pi * h * shaft_hz * t + h) for h in range(1, 6))
    x += 2.0 * np.cos(2 * np.pi * 331.0 * t) + rng.normal(0, 0.3, n)
    f, a = amplitude_spectrum(x, fs)
    est = estimate_shaft_hz(f, a, 5.0, 60.0)
    # 0.1 %: sub-bin refinement over harmonics (bin = 0.125 Hz = 0.5-1.7 %)
    assert est.shaft_hz == pytest.approx(shaft_hz, rel=1e-3)
    assert est.margin > 1.3


def test_empty_search_range_is_an_error():
    f = np.linspace(0, 100, 1001)
    with pytest.raises(ValueError, match='speed search range'):
        estimate_shaft_hz(f, np.ones_like(f), 50.0, 40.0)


# ---------------------------------------------------------------- tacho-less tracker
SKF = load_bearing('SKF_6205_2RS').fault_orders()
NICE = load_bearing('MFPT_NICE').fault_orders()


def test_inter_harmonic_penalty_keeps_the_comb_off_the_octave():
    # harmonics 1..6 of f: the comb of 2 f is a subset of that of f; with the odd
    # harmonics present the inter-harmonic term makes f win by their summed level
    df, f0 = 0.25, 20.0
    s = np.zeros(2000)
    for h in range(1, 7):
        s[int(round(h * f0 / df))] = 2.0
    c = harmonic_comb(s, df, [f0, 2 * f0], 6)
    assert c[0] == pytest.approx(12.0) and c[1] == pytest.approx(6.0 - 0.5 * 6.0)


def test_envelope_fault_series_is_explained_by_the_true_speed_not_by_a_fifth_of_it():
    # SES lines at k BPFO (slip 1 %) and 1x: f explains all; f / 5 (the CWRU OR007 trap,
    # BPFO = 3.585 f ~ 18 f/5) explains 1x and 1 BPFO only as orders 5 and 18 (not counted),
    # 2 and 3 BPFO at most by chance on its own fault series (BPFI(f/5) + f/5 is within the
    # slip range of 1 BPFO): at most half of the lines
    f = 29.93
    lines = np.array([f, *(k * SKF['BPFO'] * f * 0.99 for k in (1, 2, 3))])
    strength = np.ones(lines.size)
    assert explained_share(f, lines, strength, SKF, 0.73) == pytest.approx(1.0)
    assert explained_share(f / 5, lines, strength, SKF, 0.73) <= 0.5
    assert explained_share(3 * f / 5, lines, strength, SKF, 0.73) <= 0.5


def test_noise_is_uncertain_and_never_locks():
    """White noise has no shaft series: no window may lock (a doubtful estimate must not
    let the fault search run)."""
    rng = np.random.default_rng(0)
    tr = TachoLessSpeed(1.0, 40.0, SKF)
    states = [tr.update(rng.normal(0, 1, (2, 16384)), 12000.0).state for _ in range(6)]
    assert states == ['uncertain'] * 6


def test_two_candidate_series_of_equal_strength_are_uncertain_with_both_candidates():
    """Two shaft-like series (17 and 23 Hz, equal lines): no hypothesis beats the other
    by the lock margin, so the state is 'uncertain' and both are listed."""
    fs, n = 4096.0, 16384
    t = np.arange(n) / fs
    rng = np.random.default_rng(3)
    x = sum(np.cos(2 * np.pi * h * f * t + h) for f in (17.0, 23.0) for h in range(1, 7))
    x = x + rng.normal(0, 0.5, n)
    r = TachoLessSpeed(1.0, 40.0, SKF).update(x[None], fs)
    assert r.state == 'uncertain'
    top = sorted(c.shaft_hz for c in r.candidates[:2])
    assert top == pytest.approx([17.0, 23.0], rel=2e-3)
    assert '1020.0 rpm' in r.describe() or '1380.0 rpm' in r.describe()


def test_a_series_common_to_the_channels_beats_one_channels_own_series():
    """Channel consistency: a shaft series on all 3 channels (lines ~10 x the floor) wins
    over a stronger series (~100 x) on one channel only, which that channel alone would
    pick: the whitened log spectra are averaged over the channels."""
    fs, n, f, g = 4096.0, 16384, 13.7, 23.3
    t = np.arange(n) / fs
    rng = np.random.default_rng(5)
    common = sum(0.3 * np.cos(2 * np.pi * h * f * t + h) for h in range(1, 7))
    own = sum(3.0 * np.cos(2 * np.pi * h * g * t + h) for h in range(1, 7))
    x = np.stack([common + rng.normal(0, 1.0, n) for _ in range(3)])
    x[0] += own
    alone = TachoLessSpeed(1.0, 40.0, SKF).update(x[:1], fs)
    assert alone.shaft_hz == pytest.approx(g, rel=1e-3)
    r = TachoLessSpeed(1.0, 40.0, SKF).update(x, fs)
    assert r.locked and r.shaft_hz == pytest.approx(f, rel=1e-3)


def test_bad_search_range_is_an_error():
    with pytest.raises(ValueError, match='speed search range'):
        TachoLessSpeed(40.0, 10.0)
    with pytest.raises(ValueError, match='speed search range'):
        TachoLessSpeed(1.0, 40.0).update(np.zeros((1, 64)), 100.0)


def test_log_whitened_measures_a_line_against_its_local_floor():
    a = np.ones(1000)
    a[500] = 10.0
    s = log_whitened(a, 0.1, 1.0)
    assert np.exp(s[500]) == pytest.approx(10.0) and np.exp(s[200]) == pytest.approx(1.0)


def test_speed_step_is_uncertain_at_once_and_relocks_on_the_new_speed():
    """5 windows of a 20 Hz series, then 25 Hz: the first 25 Hz window contradicts the pool
    (never locked at 20 Hz on 25 Hz data), and the tracker relocks on 25 Hz within the
    pool's 5 windows."""
    fs, n = 4096.0, 16384
    t = np.arange(n) / fs
    rng = np.random.default_rng(7)

    def win(f):
        return (sum(np.cos(2 * np.pi * h * f * t + h) / h for h in range(1, 7))
                + rng.normal(0, 0.3, n))[None]
    tr = TachoLessSpeed(1.0, 40.0, SKF)
    before = [tr.update(win(20.0), fs) for _ in range(5)]
    assert all(r.locked and r.shaft_hz == pytest.approx(20.0, rel=1e-3) for r in before)
    after = [tr.update(win(25.0), fs) for _ in range(5)]
    assert not any(r.locked and abs(r.shaft_hz / 20.0 - 1) < 0.01 for r in after)
    assert after[0].state == 'uncertain'
    assert after[-1].locked and after[-1].shaft_hz == pytest.approx(25.0, rel=1e-3)


# ---------------------------------------------------------------- the fault's own modulation
def _log_ses(lines_hz, df=0.25, fmax=800.0, level=3.0):
    """A log-whitened SES (0 = floor) with lines ``level`` (log) over the floor."""
    s = np.zeros(int(fmax / df))
    for f in lines_hz:
        s[int(round(f / df))] = level
    return df, s


def test_inner_race_sidebands_are_explained_by_the_shaft_speed_only():
    """BPFI 1 % slipped with sidebands at +/- 1, 2 f: the true f explains all four; f/2
    (whose centre k = 2 is the true BPFI) lacks its first pair (+/- f/2); 2 f's centre range
    holds nothing; a 1.5 % wrong speed misses the pair (1.5 % of 30 Hz is 1.8 bins off)."""
    from bearing_diag.dsp.speed import modulation_support
    o = load_bearing('SKF_6205_2RS').fault_orders()
    f = 29.95
    c = o['BPFI'] * f * 0.99
    df, s = _log_ses([c - 2 * f, c - f, c, c + f, c + 2 * f])
    assert modulation_support(f, df, s, o) == ('BPFI', 4)
    for wrong in (f / 2, 2 * f, 1.015 * f):
        assert modulation_support(wrong, df, s, o)[1] == 0, wrong
    assert modulation_support(f, df, np.zeros_like(s), o) == ('', 0)


def test_ball_cage_sidebands_name_the_ball_source():
    """2 BSF 3.9 % slipped (the ball spins slower) with its cage sidebands +/- FTF: source BSF."""
    from bearing_diag.dsp.speed import modulation_support
    o = load_bearing('SKF_6205_2RS').fault_orders()
    f = 29.95
    c, ftf = 2 * o['BSF'] * f * 0.961, o['FTF'] * f
    df, s = _log_ses([c - ftf, c, c + ftf])
    assert modulation_support(f, df, s, o) == ('BSF', 2)


# ------------------------------------------------- the modulation alone, without shaft lines
def _impacts(fs, dur_s, rate_hz, mod_hz, depth, seed=0, fn_hz=3000.0, zeta=0.05, noise=0.5):
    """Impacts at ``rate_hz`` (0.2 ms jitter) amplitude-modulated at ``mod_hz`` by ``depth``,
    ringing a ``fn_hz`` resonance, in white noise: a bearing fault without any shaft line in
    the raw spectrum."""
    rng = np.random.default_rng(seed)
    n = int(fs * dur_s)
    x = np.zeros(n)
    k = (np.arange(0.0, dur_s, 1.0 / rate_hz) * fs).astype(int)
    k = k + rng.integers(-2, 3, k.size)
    k = k[(k >= 0) & (k < n)]
    x[k] = 1.0 + depth * np.cos(2 * np.pi * mod_hz * k / fs)
    tt = np.arange(int(0.01 * fs)) / fs
    h = np.exp(-zeta * 2 * np.pi * fn_hz * tt) * np.sin(2 * np.pi * fn_hz * tt)
    y = np.convolve(x, h)[:n]
    return y / y.std() + noise * rng.standard_normal(n)


def _track(x, fs, orders, n=16384, hop=4096):
    tr = TachoLessSpeed(1.0, 40.0, orders)
    return [tr.update(x[None, i:i + n], fs) for i in range(0, x.size - n + 1, hop)]


@pytest.mark.parametrize('shaft_hz', [17.3, 29.95, 36.1])
def test_inner_race_sidebands_give_the_speed_without_shaft_lines(shaft_hz):
    """BPFI 1 % slipped, its impacts modulated at the shaft rate (depth 0.8), no shaft
    harmonic in the raw spectrum, 12 kHz, 1.37 s windows (0.73 Hz bins): the comb has
    nothing, the sideband spacing gives the speed in every window. Tolerance: 1.5 x the
    stated uncertainty (half a bin per line propagated through the fit; a line in noise is
    located to ~0.7 bin, measured 1.05 x at worst), which is itself under 1 % here."""
    o = load_bearing('SKF_6205_2RS').fault_orders()
    x = _impacts(12000.0, 3.0, o['BPFI'] * shaft_hz * 0.99, shaft_hz, 0.8)
    res = _track(x, 12000.0, o)
    assert all(r.locked and r.source == 'BPFI sidebands' for r in res), [
        (r.state, r.source) for r in res]
    for r in res:
        assert 0 < r.uncertainty < 0.01
        assert abs(r.shaft_hz / shaft_hz - 1) <= 1.5 * r.uncertainty, (r.shaft_hz, r.uncertainty)


def test_ball_cage_sidebands_give_the_speed_with_the_cage_slip_in_its_uncertainty():
    """2 BSF 3 % slipped, modulated at the cage rate 1.5 % slow: 'BSF sidebands' in most
    windows; the uncertainty holds the cage slip's half range (1 %) on top of the fit's, and
    the error stays within 1.5 x it."""
    from bearing_diag.dsp.speed import CAGE_SLIP
    o = load_bearing('SKF_6205_2RS').fault_orders()
    f = 36.1
    x = _impacts(12000.0, 3.0, 2 * o['BSF'] * f * 0.97, o['FTF'] * f * 0.985, 0.8)
    res = _track(x, 12000.0, o)
    locked = [r for r in res if r.locked]
    assert len(locked) >= 3 and all(r.source == 'BSF sidebands' for r in locked)
    for r in locked:
        assert r.uncertainty >= 0.5 * (CAGE_SLIP[1] - CAGE_SLIP[0])
        assert abs(r.shaft_hz / f - 1) <= 1.5 * r.uncertainty


def test_an_unmodulated_fault_series_gives_no_speed():
    """Outer-race-like impacts at BPFO without modulation and no shaft lines: nothing in the
    vibration says which shaft speed they belong to (BPFO of f, BPFI of 0.6 f, ...): every
    window stays uncertain, the fault search paused."""
    o = load_bearing('SKF_6205_2RS').fault_orders()
    x = _impacts(12000.0, 3.0, o['BPFO'] * 29.95 * 0.99, 0.0, 0.0)
    assert not any(r.locked for r in _track(x, 12000.0, o))


def test_a_sideband_pair_alone_is_not_a_speed():
    """A strong SES line with one line at equal distances below and above it could be noise:
    the pattern needs a third line (a second sideband, the other harmonic's, or the shaft
    line itself), MIN_PATTERN_LINES."""
    from bearing_diag.dsp.speed import MIN_PATTERN_LINES, modulation_estimates
    o = load_bearing('SKF_6205_2RS').fault_orders()
    f, df = 29.95, 0.25
    c = o['BPFI'] * f * 0.99
    fe = np.arange(int(800 / df)) * df

    def ses(lines):
        a = np.ones_like(fe)
        for hz in lines:
            a += 20.0 * np.exp(-0.5 * ((fe - hz) / (0.6 * df)) ** 2)
        return np.log(np.maximum(a, 1.0)), a

    assert MIN_PATTERN_LINES == 3
    assert modulation_estimates(df, *ses([c - f, c, c + f]), o, 1.0, 40.0) == []
    est = modulation_estimates(df, *ses([f, c - f, c, c + f]), o, 1.0, 40.0)
    assert len(est) == 1 and est[0].source == 'BPFI' and est[0].lines == 3
    assert abs(est[0].shaft_hz / f - 1) <= est[0].uncertainty
    assert est[0].slip == pytest.approx(0.01, abs=0.002)


def test_a_ball_lattice_read_as_inner_race_sidebands_gives_the_ball_speed():
    """A ball pit striking both races (the 0.021 in pit on its track): 2 x BSF (3 % slipped)
    weak, its cage sidebands +/- 1, 2 FTF (cage 1 % slow) and the cage lines FTF, 2 FTF
    strong, seven stronger lines of something else, so 2 x BSF is not among the strongest.
    2 x BSF - FTF is also 2 x BPFI of a shaft at the cage rate (2.2 % slipped, inside BPFI's
    range), with sidebands every FTF: a 'BPFI' reading at 0.39 x the speed explains 5 lines;
    the ball reading explains 6 (carrier, 4 sidebands, 2 cage lines less the one both share)
    and comes first, its speed within its stated uncertainty (which holds the cage slip)."""
    from bearing_diag.dsp.speed import modulation_estimates
    o = load_bearing('SKF_6205_2RS').fault_orders()
    f, df = 28.83, 0.25
    c, ftf = 2 * o['BSF'] * f * 0.97, o['FTF'] * f * 0.99
    fe = np.arange(int(800 / df)) * df

    def line(hz, level):
        return level * np.exp(-0.5 * ((fe - hz) / (0.6 * df)) ** 2)

    a = np.ones_like(fe) + line(c, 4.0) + line(c - ftf, 25.0)
    for hz in (ftf, 2 * ftf, c - 2 * ftf, c + ftf, c + 2 * ftf):
        a += line(hz, 20.0)
    for hz in (331.1, 389.7, 433.3, 487.9, 523.1, 601.7, 719.9):
        a += line(hz, 30.0)             # on no lattice of f: with 2 x BSF - FTF the 8
        #                                 strongest lines, which carriers are tried among
    est = modulation_estimates(df, np.log(np.maximum(a, 1.0)), a, o, 5.0, 40.0)
    assert est and est[0].source == 'BSF', [(e.source, e.shaft_hz, e.lines) for e in est]
    b = est[0]
    assert abs(b.shaft_hz / f - 1) <= b.uncertainty, (b.shaft_hz, b.uncertainty)
    inner = [e for e in est if e.source == 'BPFI']
    assert all(e.lines < b.lines for e in inner)


def test_cage_harmonics_that_share_a_bin_with_shaft_harmonics():
    """SKF 6205 (FTF 0.3983) at 1797 rpm: 5, 10 and 15 FTF lie 0.4 % below 2, 4 and 6 x the
    shaft, i.e. 0.25, 0.51 and 0.76 Hz (cage at kinematic; a cage up to CAGE_SLIP slower only
    moves them further down). In 0.732 Hz bins (12 kHz, 16384 samples) 2 and 4 share a bin
    with a cage line, 6 does not (0.76 Hz); in bins half as wide only 2 does. The odd
    harmonics lie a third of the cage spacing or more from any cage line."""
    from bearing_diag.dsp.speed import cage_shared_harmonics
    ftf = load_bearing('SKF_6205_2RS').fault_orders()['FTF']
    f = 1797.0 / 60.0
    assert cage_shared_harmonics(ftf, f, 12000.0 / 16384, 6) == (2, 4)
    assert cage_shared_harmonics(ftf, f, 6000.0 / 16384, 6) == (2,)
    assert cage_shared_harmonics(0.0, f, 0.732, 6) == ()
