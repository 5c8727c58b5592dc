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
