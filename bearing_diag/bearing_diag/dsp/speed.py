"""Tacho-less shaft speed estimation from the vibration itself.

Shaft-locked excitations (unbalance, misalignment, coupling) put a harmonic series
``h * f_shaft`` into the acceleration spectrum.

:func:`estimate_shaft_hz` (one spectrum) is the fundamental of the strongest harmonic
series in a search range: the amplitude spectrum is whitened by its running median (so
that resonances do not dominate), and for every candidate fundamental ``f`` the score is
``sum_h log(max(1, S(h f)))`` over ``h = 1..H``, with ``S`` the whitened spectrum
maximised over +/- 1 bin. A sub-harmonic ``f/2`` collects only half of the lines and
loses; the fundamental must itself stand out. The winner is refined below one bin on its
harmonics. This is a harmonic-sum pitch estimator (Hermes 1988) applied to the shaft
series, the spectral-comb form of the tacho-less methods reviewed by Leclere et al. (2016).

:class:`TachoLessSpeed` (window after window, what the node runs without a speed input)
adds what bearing data need (docs/diagnostics.md, "Tacho-less speed"): an inter-harmonic
penalty in the comb, the channels averaged, the hypotheses tested on the envelope
spectrum against the catalog's fault orders (fault lines are not shaft orders: on CWRU
OR007 the lattice ``a BPFO + b f`` with BPFO = 3.585 f ~ 18 f/5 makes the raw comb pick
``f/5``), pooling over windows and a 'locked' / 'uncertain' state, and the fault's own
modulation (:func:`modulation_estimates`: the shaft-rate sidebands of BPFI and the cage
sidebands of 2 x BSF measure the speed where the raw spectrum has no shaft lines).

References
----------
D. J. Hermes, "Measurement of pitch by subharmonic summation", JASA 83 (1988) 257-264.
Q. Leclere, H. Andre, J. Antoni, "A multi-order probabilistic approach for
Instantaneous Angular Speed tracking", MSSP 81 (2016) 375-386.
R. B. Randall, J. Antoni, "Rolling element bearing diagnostics -- A tutorial",
MSSP 25 (2011) 485-520 (fault frequencies, slip, modulation sidebands).
N. Sawalhi, R. B. Randall, "Signal pre-whitening using cepstrum editing (liftering) to
enhance fault detection in rolling element bearings", COMADEM 2011.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Tuple

import numpy as np
from scipy.ndimage import maximum_filter1d, median_filter

from .envelope import prewhiten, segment_dft, windowed_ses, windowed_squared_envelope
from .spectrum import amplitude_from_dft, refine_peak


@dataclass
class SpeedEstimate:
    shaft_hz: float        # estimated shaft frequency [Hz]
    score: float           # harmonic-sum score of the winner [-]
    margin: float          # winner score / best score outside +/- 5 % of it [-] (> 1.3: clear)


def whiten_median(amplitude, width_bins: int) -> np.ndarray:
    """Spectrum divided by its running median over ``width_bins`` (>= 3) bins."""
    a = np.asarray(amplitude, dtype=np.float64)
    med = median_filter(a, size=max(3, int(width_bins) | 1), mode='nearest')
    return a / np.maximum(med, np.finfo(float).tiny)


def estimate_shaft_hz(freqs, amplitude, f_min_hz: float, f_max_hz: float,
                      harmonics: int = 6) -> SpeedEstimate:
    """Shaft frequency [Hz] from the harmonic series in an amplitude spectrum.

    Parameters
    ----------
    freqs : array_like, shape (m,)
        Equally spaced frequencies [Hz] from 0.
    amplitude : array_like, shape (m,)
        Amplitude spectrum (any unit), e.g. from
        :func:`~bearing_diag.dsp.spectrum.amplitude_spectrum` (average over channels
        for a multi-channel sensor).
    f_min_hz, f_max_hz : float
        Search range of the shaft frequency [Hz] (the machine's speed range).
    harmonics : int
        Harmonics summed.

    Returns
    -------
    SpeedEstimate
    """
    f = np.asarray(freqs, dtype=np.float64)
    a = np.asarray(amplitude, dtype=np.float64)
    df = f[1] - f[0]
    if not (0 < f_min_hz < f_max_hz) or harmonics * f_max_hz > f[-1]:
        f_max_hz = min(f_max_hz, f[-1] / harmonics)
        if not (0 < f_min_hz < f_max_hz):
            raise ValueError(f'speed search range [{f_min_hz}, {f_max_hz}] Hz is empty or beyond '
                             f'the spectrum (max {f[-1]:g} Hz / {harmonics} harmonics)')
    # the fundamental must lie >= 8 bins from DC: below, the whitening median is biased by
    # the spectrum's rise towards DC and sub-harmonics win
    f_min_hz = max(f_min_hz, 8.0 * df)
    if f_min_hz >= f_max_hz:
        raise ValueError(f'speed search range [{f_min_hz:g}, {f_max_hz:g}] Hz is empty at this '
                         f'resolution ({df:g} Hz bins); lengthen the window or raise '
                         'speed_search_max_hz')
    width = max(9, int(round(0.5 * f_min_hz / df)) * 2 + 1)
    s = maximum_filter1d(np.log(np.maximum(whiten_median(a, width), 1.0)), size=3, mode='nearest')
    cand = np.arange(max(1, int(math.ceil(f_min_hz / df))), int(f_max_hz / df) + 1)
    score = np.zeros(cand.size)
    for h in range(1, harmonics + 1):
        score += s[np.minimum(np.round(cand * h).astype(np.intp), s.size - 1)]
    fund = s[cand]
    score = np.where(fund > math.log(3.0), score, 0.0)   # the fundamental itself must
                                                         # stand out (>= 3 x floor)
    i = int(np.argmax(score))
    best = score[i]
    far = np.abs(cand - cand[i]) > 0.05 * cand[i]
    margin = float(best / max(score[far].max(), 1e-12)) if far.any() else float('inf')
    # refine: fundamental first, then each clear harmonic at h x the running estimate
    est = float(cand[i] * df)
    f1, _ = refine_peak(f, a, est, 1.0 * df)
    if math.isfinite(f1):
        est = f1
    num, den = est, 1.0            # h = 1 term of sum(h f_h), sum(h^2)
    for h in range(2, harmonics + 1):
        fh, _ = refine_peak(f, a, h * est, 1.0 * df)
        if math.isfinite(fh) and s[int(round(fh / df))] > math.log(3.0):     # line >= 3 x floor
            num += h * fh           # least squares through the origin: sum(h f_h) / sum(h^2)
            den += h * h
            est = num / den
    shaft = est
    return SpeedEstimate(shaft, float(best), margin)


class AngleHistory:
    """Shaft-angle knots from an encoder (ShaftState) or a tachometer, for order tracking.

    Keeps ``(t [s], unwrapped angle [rad])`` knots of the last ``keep_s`` seconds and
    answers, for an analysis window ``[t0, t1]``, the knots that cover it. A window may
    extend past the newest knot by ``max_extrapolation_s`` (the speed message of the
    window's end may arrive after the accelerometer block); beyond that the speed is
    stale and the window gets no speed.
    """

    def __init__(self, keep_s: float = 120.0, max_extrapolation_s: float = 0.5):
        self.keep_s = float(keep_s)
        self.max_extrapolation_s = float(max_extrapolation_s)
        self._t: list = []
        self._a: list = []

    def __len__(self) -> int:
        return len(self._t)

    @property
    def latest_t(self) -> float:
        return self._t[-1] if self._t else float('-inf')

    def add(self, t_s: float, angle_rad: float) -> bool:
        """Add one knot; knots must come in time order with non-decreasing angle.

        Returns False (knot ignored) for an out-of-order or backwards knot.
        """
        if not (math.isfinite(t_s) and math.isfinite(angle_rad)):
            return False
        if self._t and (t_s <= self._t[-1] or angle_rad < self._a[-1]):
            if t_s < self._t[-1] - 1.0 or angle_rad < self._a[-1] - 1e-9:
                self.clear()          # time jumped back (bag looped, rig restarted): start over
            else:
                return False
        self._t.append(float(t_s))
        self._a.append(float(angle_rad))
        cut = 0
        while cut < len(self._t) and self._t[cut] < self._t[-1] - self.keep_s:
            cut += 1
        if cut:
            del self._t[:cut]
            del self._a[:cut]
        return True

    def add_pulses(self, t_ref_s: float, offsets_s, first_pulse_index: int, ppr: int) -> None:
        """Tachometer pulses: pulse k at ``t_ref + offsets[k]`` has angle 2 pi (first + k) /
        ppr."""
        for k, off in enumerate(offsets_s):
            self.add(t_ref_s + float(off), 2.0 * math.pi * (first_pulse_index + k) / max(1, ppr))

    def clear(self) -> None:
        self._t.clear()
        self._a.clear()

    def knots_for(self, t0_s: float, t1_s: float):
        """``(t, angle)`` arrays covering ``[t0_s, t1_s]``, or None when they do not."""
        if (len(self._t) < 2 or self._t[0] > t0_s + self.max_extrapolation_s
                or self._t[-1] < t1_s - self.max_extrapolation_s):
            return None
        t = np.asarray(self._t)
        i0 = max(0, int(np.searchsorted(t, t0_s)) - 2)
        i1 = min(t.size, int(np.searchsorted(t, t1_s)) + 2)
        if i1 - i0 < 2:
            return None
        return t[i0:i1], np.asarray(self._a[i0:i1])


# ---------------------------------------------------------------------------------------
# Tacho-less speed with fault-line explanation, across channels and windows
# ---------------------------------------------------------------------------------------

#: Relative step of the candidate grid of :func:`shaft_candidates` [-].
GRID_STEP = 0.001
#: Whitened level a line must reach to count as a line (amplitude over its running median).
LINE_LEVEL = 3.0
#: Comb score (relative to the window's best) from which a hypothesis competes on the envelope.
COMPETITIVE_COMB = 0.7


#: Slip range of the modulated line searched by :func:`modulation_support` [-]: a race
#: fault's fundamental (-1..+3 % below, as the detection), and the ball's 2 x BSF down to 6 %
#: below (the multibody balls spin 5.4-6.2 % slow on the CWRU stand's light loads; the
#: detection searches wider still, detection.BALL_SPIN_SLIP x its slip tolerance).
MOD_SLIP = {'BPFI': (0.03, 0.01), 'BSF': (0.06, 0.01)}


def modulation_support(shaft_hz: float, df_env: float, s_env, fault_orders) -> Tuple[str, int]:
    """How well a shaft-frequency hypothesis explains a fault's own modulation in the envelope.

    An inner-race spall turns with the shaft, so its envelope line at ``k BPFI`` (k = 1, 2)
    carries sidebands at ``+/- j f_shaft`` (j = 1, 2): their spacing is the shaft frequency,
    whatever the slip. A ball spall passes the load zone once per cage turn, so its
    ``2 BSF`` line carries sidebands at ``+/- j FTF`` (Randall & Antoni 2011, Sec. 2.1). For
    ``shaft_hz`` [Hz] the modulated line is the largest bin of ``s_env`` (log-whitened SES,
    bins of ``df_env`` Hz) in its slip range (``MOD_SLIP``) standing ``LINE_LEVEL`` over its
    floor, and a sideband counts when ``s_env`` reaches ``LINE_LEVEL`` within +/- 1 bin of
    ``centre + j spacing``.

    Returns
    -------
    (source, sidebands) : (str, int)
        The fault whose modulation is best explained ('BPFI' or 'BSF'; '' when none) and
        its number of sidebands found (0..4).
    """
    s = np.asarray(s_env)
    lvl = math.log(LINE_LEVEL)
    fo = dict(fault_orders or {})

    def peak(lo_hz, hi_hz):
        k0, k1 = max(4, int(math.floor(lo_hz / df_env))), min(s.size - 1,
                                                              int(math.ceil(hi_hz / df_env)))
        if k1 <= k0:
            return None
        k = k0 + int(np.argmax(s[k0:k1 + 1]))
        return k if s[k] > lvl else None

    def near(hz):
        k = int(round(hz / df_env))
        return 4 <= k < s.size - 1 and s[k - 1:k + 2].max() > lvl

    best = ('', 0)
    for src, order, spacing in _modulation_models(fo):
        below, above = MOD_SLIP[src]
        k = peak(order * shaft_hz * (1 - below), order * shaft_hz * (1 + above))
        if k is None:
            continue
        c, d = k * df_env, spacing * shaft_hz
        if not (near(c - d) and near(c + d)):
            continue                     # amplitude modulation: the first pair, both sides
        n_sb = 2 + sum(near(c + j * d) for j in (-2, 2))
        if n_sb > best[1]:
            best = (src, int(n_sb))
    return best


#: Cage slip range [-]: the cage turns 0..2 % slower than kinematic (rolling with slip under
#: load; the multibody model's cage runs 1.8 % slow on a CWRU 6205 at 1797 rpm). A speed from
#: the cage spacing is taken at the range's centre, off by at most its half width.
CAGE_SLIP = (0.0, 0.02)
#: The cage slip a speed from the cage spacing is taken at (the centre of CAGE_SLIP) [-].
CAGE_SLIP_CENTRE = 0.5 * (CAGE_SLIP[0] + CAGE_SLIP[1])


def _modulation_models(fault_orders, cage_slip: float = 0.0) -> list:
    """The modulated fault lines a speed is read from: ``(source, carrier order, sideband
    spacing order)`` of ``k BPFI`` (k = 1, 2; shaft-rate sidebands) and ``2 BSF`` (sidebands at
    the cage rate, ``FTF (1 - cage_slip)``), those the ``fault_orders`` have."""
    fo = fault_orders
    models = []
    if fo.get('BPFI', 0) > 0:
        models += [('BPFI', k * fo['BPFI'], 1.0) for k in (1, 2)]
    if fo.get('BSF', 0) > 0 and fo.get('FTF', 0) > 0:
        models.append(('BSF', 2.0 * fo['BSF'], fo['FTF'] * (1.0 - cage_slip)))
    return models


#: Pattern lines (sidebands and shaft or cage lines) a modulation estimate needs, the
#: ``+/- 1`` pair included (a pair alone: two noise lines at equal distance from a strong one).
MIN_PATTERN_LINES = 3


@dataclass
class ModulationEstimate:
    """A shaft frequency from a fault's own modulation (:func:`modulation_estimates`)."""

    shaft_hz: float        # shaft frequency from the sideband spacing [Hz]
    source: str            # 'BPFI' (shaft-rate sidebands) or 'BSF' (cage sidebands of 2 x BSF)
    lines: int             # pattern lines found: sidebands and shaft (or cage) lines [-]
    uncertainty: float     # relative uncertainty of ``shaft_hz`` [-] (see the function)
    slip: float            # the carrier's slip against the kinematic order at ``shaft_hz`` [-]
    spacing_hz: float = float('nan')   # the measured sideband spacing [Hz] (shaft or cage rate)
    resolution: float = float('nan')   # the fit's part of ``uncertainty`` [-]


def _lines_all(s_env, df_env: float, f_hi_hz: float):
    """Every local maximum of a log-whitened SES over ``log LINE_LEVEL``, below ``f_hi_hz``."""
    return envelope_lines(s_env, df_env, f_hi_hz, top=1 << 30)


def _modulation_pattern(f0: float, src: str, df: float, s, fe, ses, fault_orders):
    """Refine the shaft frequency ``f0`` [Hz] on the modulation pattern of ``src``.

    Returns ``(shaft_hz, lines, uncertainty, slip, pairs)`` or None when no carrier stands.
    Every line is located by :func:`refine_peak` on the linear SES ``ses``; the positions
    are fitted by least squares: carrier ``c_k``, sidebands ``c_k +/- j a f`` and the
    modulation lines ``h a f`` themselves (``a`` = 1 for the shaft, the cage order for the
    ball), unknowns ``f`` and the ``c_k``. A line's position is taken as known to half a
    bin, or to the fit's residual scatter when that is larger; the relative uncertainty
    of ``f`` is that propagated through the fit (``sigma sqrt((A^T A)^-1_ff) / f``).
    """
    lvl = math.log(LINE_LEVEL)
    mine = [(o, d) for m, o, d in _modulation_models(fault_orders, CAGE_SLIP_CENTRE) if m == src]
    carriers, spacing = [o for o, _ in mine], mine[0][1]
    below, above = MOD_SLIP[src]
    n = s.size

    def stands(hz):
        k = int(round(hz / df))
        return 4 <= k < n - 1 and s[k] > lvl

    def locate(hz):
        p, _ = refine_peak(fe, ses, hz, df)
        return p if math.isfinite(p) and abs(p - hz) <= 1.5 * df else float('nan')

    rows, obs = [], []        # design rows [f, c_1, c_2, ...] and positions [Hz]
    nc = len(carriers)
    lines = pairs = 0
    first = None              # (column, order) of the first carrier found: its slip
    d = spacing * f0
    for ic, order in enumerate(carriers):
        k0 = max(4, int(math.floor(order * f0 * (1 - below) / df)))
        k1 = min(n - 2, int(math.ceil(order * f0 * (1 + above) / df)))
        if k1 <= k0:
            continue
        kc = k0 + int(np.argmax(s[k0:k1 + 1]))
        if s[kc] <= lvl:
            continue
        pc = locate(kc * df)
        if not math.isfinite(pc):
            continue
        unit = [0.0] * (1 + nc)
        unit[1 + ic] = 1.0
        rows.append(unit)
        obs.append(pc)
        if first is None:
            first = (1 + ic, order)
        for j in (1, 2):
            got = []
            for sign in (-1, 1):
                hz = pc + sign * j * d
                p = locate(hz) if stands(hz) else float('nan')
                if math.isfinite(p):
                    r = list(unit)
                    r[0] = sign * j * spacing
                    rows.append(r)
                    obs.append(p)
                    got.append(sign)
            lines += len(got)
            pairs += (j == 1 and len(got) == 2)
    if not rows:
        return None
    for h in (1, 2):              # the modulation line itself (shaft rate, or the cage's)
        hz = h * d
        if stands(hz):
            p = locate(hz)
            if math.isfinite(p):
                r = [0.0] * (1 + nc)
                r[0] = h * spacing
                rows.append(r)
                obs.append(p)
                lines += 1
    A = np.asarray(rows)
    used = np.flatnonzero(np.abs(A).sum(axis=0) > 0)
    A = A[:, used]
    if used[0] != 0 or np.linalg.matrix_rank(A) < A.shape[1]:
        return None               # no line fixes f: carrier(s) alone
    y = np.asarray(obs)
    sol, *_ = np.linalg.lstsq(A, y, rcond=None)
    f = float(sol[0])
    cov00 = float(np.linalg.inv(A.T @ A)[0, 0])
    # a line's position: half a bin, or the fit's own scatter when the lines are noisier
    dof = A.shape[0] - A.shape[1]
    sigma = 0.5 * df
    if dof > 0:
        sigma = max(sigma, float(np.sqrt(np.sum((y - A @ sol) ** 2) / dof)))
    unc = sigma * math.sqrt(cov00) / f
    slip = 1.0 - float(sol[list(used).index(first[0])]) / (first[1] * f)
    return f, lines, unc, slip, pairs


def modulation_estimates(df_env: float, s_env, ses, fault_orders, f_min_hz: float,
                         f_max_hz: float, cluster_tol: float = 0.01, top: int = 8) -> list:
    """Shaft frequencies from a fault's own modulation in the envelope, without the comb.

    An inner-race spall turns with the shaft: its SES line ``k BPFI`` (k = 1, 2) carries
    sidebands at ``+/- j f_shaft`` and the SES has a line at ``f_shaft`` itself; a ball spall
    passes the load zone once per cage turn, so ``2 BSF`` carries ``+/- j FTF`` sidebands
    (Randall & Antoni 2011, Sec. 2.1). The spacing is the shaft (cage) rate whatever the
    fault line's slip, so it measures the speed where the raw spectrum's shaft harmonics
    are too weak for :func:`shaft_candidates`.

    Each of the ``top`` strongest SES lines is tried as the carrier ``k BPFI`` or ``2 BSF``
    of a speed in ``[f_min_hz, f_max_hz]`` (its slip range ``MOD_SLIP``): a line pair at
    equal distances below and above it (within 2 bins) gives a hypothesis, refined by
    :func:`_modulation_pattern` (least squares over the carriers, the sidebands of +/- 1,
    2 and the modulation lines at 1, 2 x the spacing, each line known to half a bin). A
    shaft-rate spacing is also tried as the cage spacing of a ball (a ball pit striking
    both races puts 2 x BSF - FTF, a 2 x BPFI of a shaft at the cage rate, among the
    strongest lines while 2 x BSF itself may not be): the reading with more lines stands.

    Parameters
    ----------
    df_env : float
        SES bin width [Hz].
    s_env : array_like
        Log-whitened SES (:func:`log_whitened`, channels averaged).
    ses : array_like
        Linear SES (channels averaged), same bins: the lines are located on it.
    fault_orders : dict
        Catalog fault orders (BPFI; BSF and FTF for the ball).
    f_min_hz, f_max_hz : float
        Search range of the shaft frequency [Hz].
    cluster_tol : float
        Relative distance under which two estimates are the same speed [-].
    top : int
        Strongest SES lines tried as carriers.

    Returns
    -------
    list of ModulationEstimate
        Distinct speeds with at least ``MIN_PATTERN_LINES`` pattern lines, the ``+/- 1``
        pair included; most lines first. ``uncertainty`` is the fit's (half a bin per line,
        or the residual scatter, propagated), plus for the ball the cage slip's half range
        ``CAGE_SLIP`` (the cage order's slip is not known; the speed is taken at its centre).
        A pattern whose spacing is an integer n >= 2 times another's (within both fits and
        2 bins) is dropped: its lines are the other's lattice (a ball's cage sidebands every
        FTF also stand every 2 FTF, a "BPFI" of a shaft at 2 FTF).
    """
    s = np.asarray(s_env, dtype=np.float64)
    a = np.asarray(ses, dtype=np.float64)
    fo = dict(fault_orders or {})
    df = float(df_env)
    fe = np.arange(a.size) * df
    models = _modulation_models(fo, CAGE_SLIP_CENTRE)
    if not models:
        return []
    f_hi = min(s.size, a.size) * df
    lf, ls = _lines_all(s[:a.size], df, f_hi)
    if lf.size == 0:
        return []
    carriers = lf[np.argsort(ls)[::-1][:top]]
    hyps = []
    for src, order, spacing in models:
        below, above = MOD_SLIP[src]
        for c in carriers:
            lo_f = max(f_min_hz, c / (order * (1 + above)))
            hi_f = min(f_max_hz, c / (order * (1 - below)))
            if lo_f >= hi_f:
                continue
            # line positions are bins (+/- 1 with the max filter's plateau): 2 bins of slack
            d_lo, d_hi = spacing * lo_f - 2 * df, spacing * hi_f + 2 * df
            low = lf[(lf >= c - d_hi) & (lf <= c - d_lo)]
            up = lf[(lf >= c + d_lo) & (lf <= c + d_hi)]
            for pl in low:
                for pu in up:
                    if abs((pu - c) - (c - pl)) <= 2 * df:
                        hyps.append((src, spacing, 0.5 * (pu - pl) / spacing, lo_f, hi_f))
    # the same lines read the other way: sidebands at the shaft rate of f are the cage
    # sidebands of a ball at f / cage order (2 x BSF -/+ FTF, 2 x BSF -/+ 2 FTF around
    # 2 x BSF - FTF read as 2 x BPFI), whose 2 x BSF need not be among the strongest lines;
    # each reading is refined on its own pattern, and the one with more lines stands
    cage = next((sp for src, _, sp in models if src == 'BSF'), None)
    if cage:
        hyps += [('BSF', cage, f0 * sp / cage, f_min_hz, f_max_hz)
                 for src, sp, f0, _, _ in list(hyps) if src == 'BPFI'
                 and f_min_hz <= f0 * sp / cage <= f_max_hz]
    out: list = []
    for src, spacing, f0, lo_f, hi_f in hyps:
        got = _modulation_pattern(f0, src, df, s, fe, a, fo)
        if got is None:
            continue
        f, lines, res, slip, pairs = got
        # the refined speed must put its carrier in the slip range, within its own uncertainty
        if (pairs < 1 or lines < MIN_PATTERN_LINES
                or not lo_f * (1 - res) <= f <= hi_f * (1 + res)):
            continue
        unc = res + (0.5 * (CAGE_SLIP[1] - CAGE_SLIP[0]) if src == 'BSF' else 0.0)
        e = ModulationEstimate(f, src, int(lines), float(unc), float(slip),
                               float(spacing * f), float(res))
        same = [i for i, o in enumerate(out) if abs(o.shaft_hz / f - 1) <= cluster_tol]
        if not same:
            out.append(e)
        elif (lines, -unc) > (out[same[0]].lines, -out[same[0]].uncertainty):
            out[same[0]] = e
    # a pattern whose spacing is n >= 2 times another's lies in that one's lattice (a ball's
    # lines every FTF hold "sidebands" every 2 FTF): the finer spacing explains it
    keep = [e for e in out if not any(
        o is not e and round(e.spacing_hz / o.spacing_hz) >= 2
        and abs(e.spacing_hz / (round(e.spacing_hz / o.spacing_hz) * o.spacing_hz) - 1)
        <= e.resolution + o.resolution + 2 * df / e.spacing_hz
        for o in out)]
    keep.sort(key=lambda e: (e.lines, -e.uncertainty), reverse=True)
    return keep


@dataclass
class SpeedCandidate:
    """One shaft-frequency hypothesis of one window (or pooled over windows)."""

    shaft_hz: float        # refined shaft frequency [Hz]
    comb: float            # raw-spectrum harmonic-sum score, normalised to the best candidate [-]
    explained: float       # share of the envelope lines this hypothesis explains, 0..1 [-]
    score: float           # comb + explained [-]
    lines: int = 0         # shaft harmonics standing LINE_LEVEL over the floor (of ``harmonics``)
    resolution: float = float('nan')   # relative 1-sigma of the refinement,
                                       # :func:`refinement_uncertainty` [-]
    cage_clean_hz: float = float('nan')  # refined without the harmonics a cage harmonic
    #                                      shares a bin with (cage_shared_harmonics) [Hz]
    cage_clean_resolution: float = float('nan')  # its relative uncertainty [-]
    cage_clean_lines: int = 0                    # the harmonics it used


@dataclass
class TachoLessResult:
    """What :class:`TachoLessSpeed` knows after one window."""

    shaft_hz: float                    # best estimate [Hz] (also when
                                       # uncertain: do not use it then)
    state: str                         # 'locked' or 'uncertain'
    candidates: list                   # [SpeedCandidate], best first (pooled scores)
    windows_used: int                  # windows pooled into this result
    margin: float                      # best score / best score of a distinct candidate [-]
    uncertainty: float = float('nan')  # relative uncertainty of ``shaft_hz``
                                       # [-] (:meth:`TachoLessSpeed._pool`)
    source: str = 'comb'               # 'comb' (shaft harmonics), or
                                       # 'comb+BPFI' / 'comb+BSF': a comb
    #                                    candidate the fault's modulation
    #                                    decided for, or 'BPFI sidebands' /
    #                                    'BSF sidebands': the modulation's
    #                                    own fit (TachoLessSpeed.update)

    @property
    def locked(self) -> bool:
        return self.state == 'locked'

    def describe(self, n: int = 3) -> str:
        """'1796.0 rpm (1.93), 359.2 rpm (1.71)': the candidates for a status message."""
        return ', '.join(f'{60 * c.shaft_hz:.1f} rpm ({c.score:.2f})' for c in self.candidates[:n])


def refinement_uncertainty(df: float, shaft_hz: float, lines: int, orders=None) -> float:
    """Relative uncertainty [-] of a shaft frequency refined on ``lines`` harmonics.

    Each harmonic's peak is taken as known to half a bin ``df`` [Hz] (a conservative bound
    for the sub-bin interpolation); the least-squares fundamental through 0 of harmonics
    ``h = 1..lines`` then has the error ``0.5 df / sqrt(sum h^2)``, relative to
    ``shaft_hz`` [Hz]. A candidate that was not refined (``lines`` 0) is known to half a
    bin of its fundamental. ``orders``, when given, are the harmonics the ``lines`` come
    from instead of ``1..lines`` (the first ``lines`` of them).
    """
    if not (shaft_hz > 0 and df > 0):
        return float('nan')
    n = max(1, int(lines))
    h = (np.arange(1, n + 1, dtype=float) if orders is None
         else np.asarray(list(orders)[:n], dtype=float))
    return float(0.5 * df / math.sqrt(float((h * h).sum())) / shaft_hz)


def log_whitened(amplitude, df: float, f_min_hz: float) -> np.ndarray:
    """``log(max(1, A / floor(A)))``, max-filtered over +/- 1 bin, along the last axis.

    The floor is the median of blocks of about half the lowest shaft frequency (>= 9
    bins), interpolated linearly between the block centres: a line is measured against
    its local floor, not against a resonance, at O(n) cost (a running median costs
    ~10 x more and gives the same lines).
    """
    a = np.asarray(amplitude, dtype=np.float64)
    width = max(9, int(round(0.5 * f_min_hz / df)) * 2 + 1)
    m = a.shape[-1]
    nb = max(1, m // width)
    blocks = a[..., :nb * width].reshape(a.shape[:-1] + (nb, width))
    med = np.median(blocks, axis=-1)
    centres = (np.arange(nb) + 0.5) * width - 0.5
    k = np.arange(m)
    floor = np.stack([np.interp(k, centres, r) for r in med.reshape(-1, nb)]).reshape(a.shape)
    s = np.log(np.maximum(a / np.maximum(floor, np.finfo(float).tiny), 1.0))
    return maximum_filter1d(s, size=3, axis=-1, mode='nearest')


def harmonic_comb(s, df: float, grid_hz, harmonics: int, inter_weight: float = 0.5) -> np.ndarray:
    """Harmonic-sum score of each fundamental in ``grid_hz`` [Hz] on a log-whitened spectrum.

    ``sum_h s(h f) - inter_weight * sum_h s((h - 1/2) f)``, h = 1..harmonics: the
    subharmonic summation of Hermes (1988) with the inter-harmonics subtracted, so that
    ``2 f`` (whose comb is a subset of that of ``f``) does not win when the odd harmonics
    of ``f`` are there. Harmonics beyond the spectrum count 0.
    """
    g = np.asarray(grid_hz, dtype=np.float64)
    h = np.arange(1, harmonics + 1, dtype=np.float64)
    k = np.rint(np.outer(g, h) / df).astype(np.intp)
    ki = np.rint(np.outer(g, h - 0.5) / df).astype(np.intp)
    ok, oki = k < s.size, ki < s.size
    sc = np.where(ok, s[np.minimum(k, s.size - 1)], 0.0).sum(axis=1)
    sc -= inter_weight * np.where(oki, s[np.minimum(ki, s.size - 1)], 0.0).sum(axis=1)
    return sc


def envelope_lines(s_env, df_env: float, f_hi_hz: float, min_bins: float = 4.0, top: int = 8):
    """The ``top`` strongest local maxima of a log-whitened SES over ``log LINE_LEVEL``, below
    ``f_hi_hz``.

    Returns (frequencies [Hz], strengths [log]) of the lines.
    """
    s = np.asarray(s_env)
    kmax = min(s.size - 1, int(f_hi_hz / df_env))
    k0 = max(1, int(math.ceil(min_bins)))
    if kmax <= k0 + 1:
        return np.zeros(0), np.zeros(0)
    seg = s[k0:kmax]
    # raw (unfiltered) maxima: a plateau of the max filter marks the line's bin
    pk = np.where((seg[1:-1] >= seg[:-2]) & (seg[1:-1] > seg[2:])
                  & (seg[1:-1] > math.log(LINE_LEVEL)))[0] + 1
    if pk.size > top:
        pk = pk[np.argsort(seg[pk])[::-1][:top]]
    return (pk + k0) * df_env, seg[pk]


def explained_share(shaft_hz: float, line_hz, line_strength, fault_orders, df_env: float,
                    shaft_orders: int = 3, fault_harmonics: int = 3, sidebands: int = 2,
                    slip=(-0.01, 0.03)) -> float:
    """Share (by strength) of the envelope lines a shaft frequency explains, 0..1.

    Under the hypothesis ``shaft_hz``, an SES line is explained when it is a low shaft
    order (``h f``, h <= ``shaft_orders``), a catalog fault series ``k o f (1 - s)``
    (k <= ``fault_harmonics``, slip ``s`` in ``slip``, orders BPFO, BPFI, BSF and 2 x BSF),
    or such a line's sideband at ``+/- j f`` or, for the ball, ``+/- j FTF``
    (j <= ``sidebands``; Randall & Antoni 2011, Sec. 2.1). Fault orders are not integers,
    so a sub-multiple ``f / m`` of the true speed, whose comb picks up the fault lines
    and their intermodulation in the raw spectrum, explains the envelope's fault lines
    only as high shaft orders, which are not counted: that is what lets the fault series
    decide between ``f`` and ``f / 5`` on CWRU OR007 (BPFO = 3.585 f ~ 18 f / 5).
    """
    lf = np.asarray(line_hz, dtype=np.float64)
    ls = np.asarray(line_strength, dtype=np.float64)
    if lf.size == 0 or not shaft_hz > 0:
        return 0.0
    f = float(shaft_hz)
    tol = np.maximum(1.5 * df_env, 0.003 * lf)
    fo = dict(fault_orders or {})
    ftf = fo.get('FTF', 0.0)
    lo, hi = [np.arange(1, shaft_orders + 1) * f], [np.arange(1, shaft_orders + 1) * f]
    j = np.arange(-sidebands, sidebands + 1, dtype=np.float64)
    k = np.arange(1, fault_harmonics + 1, dtype=np.float64)
    # fault series with their physical modulation: the outer race is fixed in the load zone
    # (no sidebands), the inner race turns with the shaft
    # (+/- j f), the ball with the cage (+/- j FTF)
    series = []
    if 'BPFO' in fo:
        series.append((fo['BPFO'], 0.0))
    if 'BPFI' in fo:
        series.append((fo['BPFI'], f))
    if 'BSF' in fo:
        series += [(fo['BSF'], ftf * f), (2 * fo['BSF'], ftf * f)]
    for o, spacing in series:
        base = k[:, None] * o * f
        side = (j * spacing)[None, :]
        lo.append((base * (1 - slip[1]) + side).ravel())
        hi.append((base * (1 - slip[0]) + side).ravel())
    lo, hi = np.concatenate(lo), np.concatenate(hi)
    hit = np.any((lf[:, None] >= lo[None] - tol[:, None]) & (
        lf[:, None] <= hi[None] + tol[:, None]), axis=1)
    total = ls.sum()
    return float(ls[hit].sum() / total) if total > 0 else 0.0


def refine_shaft_hz(freqs, amplitude, s_log, f0: float, harmonics: int,
                    skip=()) -> Tuple[float, int]:
    """Shaft frequency below one bin from its clear harmonics (least squares through 0).

    Harmonic ``h`` is located with :func:`~bearing_diag.dsp.spectrum.refine_peak` within
    +/- 1 bin of ``h`` times the running estimate, and used when it stands ``LINE_LEVEL``
    over the floor; the running estimate is ``sum(h f_h) / sum(h^2)`` over the lines so
    far, so each harmonic is searched where the lower ones put it. Harmonics in ``skip``
    are not used (another line family shares their bin: :func:`cage_shared_harmonics`).

    Returns (shaft frequency [Hz], number of harmonics used).
    """
    f = np.asarray(freqs)
    df = f[1] - f[0]
    est = float(f0)
    num = den = 0.0
    used = 0
    for h in range(1, harmonics + 1):
        if h * est + df > f[-1]:
            break
        if h in skip:
            continue
        fh, _ = refine_peak(f, amplitude, h * est, df)
        if not math.isfinite(fh):
            continue
        if s_log[int(round(fh / df))] > math.log(LINE_LEVEL) and abs(fh - h * est) <= df:
            num += h * fh
            den += h * h
            est = num / den
            used += 1
    return (est if den > 0 else float(f0)), used


def cage_shared_harmonics(ftf_order: float, shaft_hz: float, df: float,
                          harmonics: int) -> Tuple[int, ...]:
    """Shaft harmonics ``h`` (1..``harmonics``) that a cage harmonic ``n FTF`` shares a bin
    with: within ``df`` [Hz] of ``h shaft_hz`` [Hz] for a cage 0..``CAGE_SLIP`` slow.

    A ball fault that strikes modulates its impacts at the cage rate, and its raw spectrum
    holds lines every FTF; where one falls within a bin of a shaft harmonic the two merge
    into one peak between them, which pulls a comb refinement (SKF 6205: FTF 0.3983, so
    5, 10 and 15 FTF lie 0.4 % below 2, 4 and 6 x the shaft)."""
    if not (ftf_order > 0 and shaft_hz > 0 and df > 0):
        return ()
    lo = ftf_order * (1.0 - CAGE_SLIP[1])              # cage orders of that slip range
    hi = ftf_order * (1.0 - CAGE_SLIP[0])
    out = []
    for h in range(1, harmonics + 1):
        n_lo = max(1, math.floor(h / hi))
        for n_ in range(n_lo, math.ceil(h / lo) + 1):
            # distance from h f to the interval n [lo, hi] f, in Hz
            d = max(0.0, n_ * lo * shaft_hz - h * shaft_hz, h * shaft_hz - n_ * hi * shaft_hz)
            if d <= df:
                out.append(h)
                break
    return tuple(out)


def shaft_candidates(x, fs: float, f_min_hz: float, f_max_hz: float, fault_orders=None,
                     harmonics: int = 6, max_candidates: int = 6, window: str = 'hann',
                     envelope_out=None):
    """Shaft-frequency hypotheses of one window, scored on the raw and the envelope spectrum.

    Parameters
    ----------
    x : array_like, shape (C, n) or (n,)
        Window [any unit]; all channels see the same shaft.
    fs : float
        Sample rate [Hz].
    f_min_hz, f_max_hz : float
        Search range of the shaft frequency [Hz].
    fault_orders : dict, optional
        Catalog fault orders of the monitored bearing
        (:meth:`~bearing_common.catalog.Bearing.fault_orders`); used to explain envelope lines.
    harmonics : int
        Shaft harmonics of the comb.
    max_candidates : int
        Hypotheses returned.
    envelope_out : list, optional
        When given, ``(df_env, s_env, ses)`` of the window's pre-whitened SES (log-whitened
        and linear, channels averaged) is appended to it, also when no comb stands (for
        :func:`modulation_estimates` and :func:`modulation_support`).

    Returns
    -------
    list of SpeedCandidate, best first (empty when no comb stands out).

    Notes
    -----
    1. Raw amplitude spectrum of each channel, whitened by its running median, log,
       averaged over channels (a line common to the channels adds up, a channel's own
       resonance does not dominate).
    2. Comb score (:func:`harmonic_comb`) on a relative grid of ``GRID_STEP`` (0.1 %),
       so the comb follows the harmonics up to ``harmonics`` without bin rounding.
       The local maxima whose fundamental stands ``LINE_LEVEL`` over the floor are the
       hypotheses, each refined on its harmonics (:func:`refine_shaft_hz`).
    3. Squared envelope spectrum of the cepstrally pre-whitened window over the usable
       band; its strongest lines are explained or not by each hypothesis
       (:func:`explained_share`).
    4. ``score = comb / max(comb) + explained``.
    """
    x = np.atleast_2d(np.asarray(x))
    n = x.shape[-1]
    df = fs / n
    X = segment_dft(x, window, dtype=np.float32)
    amp = amplitude_from_dft(X, n, window)
    freqs = np.arange(amp.shape[-1]) * df
    f_max_hz = min(f_max_hz, freqs[-1] / harmonics)
    f_min_hz = max(f_min_hz, 8.0 * df)
    if not (0 < f_min_hz < f_max_hz):
        raise ValueError(f'speed search range [{f_min_hz:g}, {f_max_hz:g}] Hz is empty at this '
                         f'resolution ({df:g} Hz bins, {harmonics} harmonics below {freqs[-1]:g} '
                         'Hz); lengthen the window or change '
                         'speed_search_min_hz/speed_search_max_hz')
    # only the comb's band is needed: (harmonics + 1) x f_max plus a floor block
    kc = min(amp.shape[-1],
             int((harmonics + 1) * f_max_hz / df) + max(9, int(0.5 * f_min_hz / df)) + 2)
    amp, freqs = amp[..., :kc], freqs[:kc]
    s = log_whitened(amp, df, f_min_hz).mean(axis=0)
    a_mean = amp.mean(axis=0)
    grid = f_min_hz * np.exp(
        np.arange(int(math.log(f_max_hz / f_min_hz) / GRID_STEP) + 1) * GRID_STEP)
    comb = harmonic_comb(s, df, grid, harmonics)
    fund_ok = s[np.minimum(np.rint(grid / df).astype(np.intp), s.size - 1)] > math.log(LINE_LEVEL)
    comb = np.where(fund_ok, comb, -np.inf)
    # local maxima of the comb, strongest first, at least 2 % apart
    loc = np.where(
        (comb[1:-1] >= comb[:-2]) & (comb[1:-1] > comb[2:]) & np.isfinite(comb[1:-1]))[0] + 1
    loc = loc[np.argsort(comb[loc])[::-1]]
    picked: list = []
    for i in loc:
        if all(abs(grid[i] / grid[j] - 1) > 0.02 for j in picked):
            picked.append(int(i))
        if len(picked) >= max_candidates:
            break
    no_comb = not picked or comb[picked[0]] <= 0
    if no_comb and envelope_out is None:
        return []
    # envelope lines
    e_w, w2, fs_e = windowed_squared_envelope(prewhiten(X), n, fs, 2.0 * fs / n, fs / 2.56, window)
    fe, ses = windowed_ses(e_w, w2, fs_e)
    dfe = fe[1] - fe[0]
    omax = max([3.0] + [v for v in (fault_orders or {}).values()]
               + [2 * (fault_orders or {}).get('BSF', 0.0)])
    f_hi = 3.2 * omax * f_max_hz
    ke = min(ses.shape[-1], int(f_hi / dfe) + max(9, int(0.5 * f_min_hz / dfe)) + 2)
    se = log_whitened(ses[..., :ke], dfe, f_min_hz).mean(axis=0)
    if envelope_out is not None:
        envelope_out.append((dfe, se, ses[..., :ke].mean(axis=0)))
    if no_comb:
        return []
    best_comb = comb[picked[0]]
    ftf = float((fault_orders or {}).get('FTF', 0.0))
    lf, ls = envelope_lines(se, dfe, f_hi)
    out = []
    for i in picked:
        if comb[i] < 0.5 * best_comb:
            # a weak comb only competes for the lock margin: no refinement (half the cost)
            if not any(abs(grid[i] / c.shaft_hz - 1) <= 0.01 for c in out):
                out.append(SpeedCandidate(float(grid[i]), float(comb[i] / best_comb), 0.0,
                                          float(comb[i] / best_comb), 0,
                                          refinement_uncertainty(df, float(grid[i]), 0)))
            continue
        f0, used = refine_shaft_hz(freqs, a_mean, s, float(grid[i]), harmonics)
        if abs(f0 / grid[i] - 1) > 0.01 or any(abs(f0 / c.shaft_hz - 1) <= 0.01 for c in out):
            continue                 # the flank of another comb maximum,
                                     # or refined onto the same series
        c = max(0.0, float(harmonic_comb(s, df, [f0], harmonics)[0] / best_comb))
        # the envelope arbitrates between competitive combs only (sub-multiples of the
        # speed whose comb picks up the fault lattice); a weak comb gets no bonus
        e = explained_share(f0, lf, ls, fault_orders, dfe) if c >= COMPETITIVE_COMB else 0.0
        cand = SpeedCandidate(f0, c, e, c + e, used, refinement_uncertainty(df, f0, used))
        shared = cage_shared_harmonics(ftf, f0, df, harmonics)
        if shared:           # the same comb without the harmonics a cage line may pull
            fc, uc = refine_shaft_hz(freqs, a_mean, s, float(grid[i]), harmonics, shared)
            if uc >= 1 and abs(fc / f0 - 1) <= 0.01:
                cand.cage_clean_hz, cand.cage_clean_lines = fc, uc
                # on the lowest uc of the harmonics left (the least favourable uc of them:
                # refine_shaft_hz does not say which it used)
                cand.cage_clean_resolution = refinement_uncertainty(
                    df, fc, uc, [h for h in range(1, harmonics + 1) if h not in shared])
        out.append(cand)
    out.sort(key=lambda c: c.score, reverse=True)
    return out


class TachoLessSpeed:
    """Shaft speed from the vibration alone, window after window, with a lock state.

    Each window is scored by :func:`shaft_candidates`; the hypotheses of the last
    ``history`` windows are pooled (scores of hypotheses within ``cluster_tol`` of each
    other add up, a window missing a hypothesis adds 0 for it). The estimate is
    *locked* when the pooled best beats every distinct hypothesis by ``min_margin``, had
    ``min_lines`` clear harmonics in one of the pooled windows, and the latest window does
    not contradict it (contradiction: its own best is another speed with ``min_lines``
    clear harmonics and the pooled best is absent from it or scores ``min_margin`` times
    less there); else *uncertain*: the node then pauses the fault search and shows the
    candidates. A clear window locks on its own (MFPT's 3 s records hold 2 windows).
    After a speed change the new speed contradicts the pooled one at once ('uncertain')
    and takes over when it leads the pool; call :meth:`reset` after a gap.

    Parameters
    ----------
    f_min_hz, f_max_hz : float
        Search range of the shaft frequency [Hz].
    fault_orders : dict, optional
        Catalog fault orders of the monitored bearing.
    history : int
        Windows pooled (>= 1).
    min_margin : float
        Pooled best / best distinct pooled score needed to lock (> 1).
    cluster_tol : float
        Relative distance under which two hypotheses are the same speed [-].
    harmonics : int
        Shaft harmonics of the comb.
    min_lines : int
        Harmonics that must stand ``LINE_LEVEL`` over the floor, in one pooled window, for
        a hypothesis to lock (noise alone has a best comb too).
    """

    def __init__(self, f_min_hz: float, f_max_hz: float, fault_orders=None, history: int = 5,
                 min_margin: float = 1.25, cluster_tol: float = 0.01, harmonics: int = 6,
                 min_lines: int = 3):
        if not (0 < f_min_hz < f_max_hz and math.isfinite(f_max_hz)):
            raise ValueError(f'speed search range needs 0 < f_min_hz < f_max_hz (got {f_min_hz}, '
                             f'{f_max_hz})')
        if history < 1 or not min_margin > 1.0 or not 0 < cluster_tol < 0.1:
            raise ValueError(f'history >= 1, min_margin > 1 and 0 < cluster_tol < 0.1 required '
                             f'(got {history}, {min_margin}, {cluster_tol})')
        self.f_min_hz, self.f_max_hz = float(f_min_hz), float(f_max_hz)
        self.fault_orders = dict(fault_orders or {})
        self.history, self.min_margin, self.cluster_tol = (int(history), float(min_margin),
                                                           float(cluster_tol))
        self.harmonics = int(harmonics)
        self.min_lines = int(min_lines)
        self._windows: list = []
        self._mod: list = []         # per pooled window: (shaft_hz, source)
                                     # the modulation decided for, or None

    #: Sidebands (of +/- 1, 2) a candidate's fault modulation needs to decide a window.
    MIN_SIDEBANDS = 2

    def reset(self) -> None:
        """Forget the pooled windows (after a gap or a speed change)."""
        self._windows.clear()
        self._mod.clear()


    def update(self, x, fs: float) -> TachoLessResult:
        """Score one window ``x`` (C, n) sampled at ``fs`` [Hz] and return the pooled state.

        Three sources, in this order:

        1. the comb over the pooled windows (:meth:`_pool`): 'locked' or 'uncertain';
        2. the comb's hypotheses tested for the fault's modulation
           (:func:`modulation_support`): when exactly one distinct speed explains the most
           sidebands (the +/- 1 pair at least), the window proceeds with it, 'locked',
           ``source`` 'comb+BPFI' or 'comb+BSF', with its comb refinement's uncertainty: it
           decides a window the comb left uncertain, and overrides a comb lock on a speed
           that explains no modulation (another machine's shaft lines);
        3. the modulation measured on its own (:func:`modulation_estimates`: the sideband
           spacing of BPFI, the cage spacing of 2 x BSF), for a window whose shaft
           harmonics are too weak for the comb: when one distinct speed has the most
           pattern lines, a window still uncertain proceeds with it. A clear comb series
           of the window (``min_lines`` harmonics) within its uncertainty gives the speed
           (its refinement is finer; ``source`` 'comb+BPFI'), else the pattern's fit
           does (``source`` 'BPFI sidebands' or 'BSF sidebands', ``uncertainty`` the
           fit's, :func:`modulation_estimates`). A comb lock on a speed with no modulation pattern
           of its own gives way to it too; one that agrees keeps its value, and so does one
           whose cage rate the pattern's spacing is (a ball fault's FTF sidebands read as
           BPFI's shaft sidebands, :meth:`_cage_rate_of`).

        When step 3 finds a pattern, it replaces step 2 (which tests each hypothesis within
        two bins and is the coarser of the two). A speed the modulation decided for carries
        over to the next pooled windows while it stays a comb hypothesis there. A 'comb+BSF'
        window is then checked against the comb without the shaft harmonics a cage harmonic
        shares a bin with (:meth:`_cage_clean`).
        """
        env: list = []
        cands = shaft_candidates(x, fs, self.f_min_hz, self.f_max_hz, self.fault_orders,
                                 self.harmonics, envelope_out=env)
        return self._cage_clean(self._decide(cands, env), cands)

    def _cage_clean(self, r: TachoLessResult, cands) -> TachoLessResult:
        """A window the ball's cage modulation decided for a comb speed ('comb+BSF') is
        known only as well as the shaft harmonics that no cage harmonic shares a bin with
        fix it (``SpeedCandidate.cage_clean_resolution``, :func:`cage_shared_harmonics`):
        a striking ball's raw lines every FTF merge with the others and pull them (SKF 6205,
        simulated CWRU 0.021 in pit: the comb 0.3-0.6 % off, beyond the refinement's own
        0.2-0.4 %). When two or more clean harmonics stand and the comb's value lies outside
        their uncertainty, the clean value and uncertainty replace the comb's; else (they
        agree, or the fundamental stands alone) the comb's value stays with the larger of
        the two uncertainties."""
        if not (r.locked and r.source == 'comb+BSF'):
            return r
        near = [c for c in cands if math.isfinite(c.cage_clean_resolution)
                and abs(c.shaft_hz / r.shaft_hz - 1) <= self.cluster_tol]
        if not near:
            return r
        c = near[0]
        if (c.cage_clean_lines >= 2
                and abs(r.shaft_hz / c.cage_clean_hz - 1) > c.cage_clean_resolution):
            # a series of its own that the comb's value lies outside of: pulled
            r.shaft_hz, r.uncertainty = c.cage_clean_hz, c.cage_clean_resolution
        else:   # they agree, or the fundamental alone: it bounds the comb's value
            r.uncertainty = (max(r.uncertainty, c.cage_clean_resolution)
                             if math.isfinite(r.uncertainty) else c.cage_clean_resolution)
        return r

    def _decide(self, cands, env) -> TachoLessResult:
        """:meth:`update`'s three sources on this window's ``cands`` and SES ``env``."""
        self._windows.append(cands)
        del self._windows[:-self.history]
        r = self._pool()
        m, ms = self._modulation_alone(env)
        if m is None:
            won = self._modulation_winner(cands, r, env)
        else:                  # the measured pattern, finer than testing each hypothesis
            # a clear comb series (min_lines harmonics) where the pattern puts the speed:
            # two sources agree, the finer gives the value (a lone fundamental could be any
            # line inside the pattern's range)
            near = [c for c in cands if c.lines >= self.min_lines
                    and math.isfinite(c.resolution) and c.resolution <= m.uncertainty
                    and abs(c.shaft_hz / m.shaft_hz - 1) <= m.uncertainty]
            won = (near[0], m.source) if near else None
        self._mod.append(None if won is None else (won[0].shaft_hz, won[1]))
        del self._mod[:-self.history]
        if won is None:
            # a speed the modulation decided for in a pooled window, still a hypothesis here
            for past in reversed(self._mod[:-1]):
                if past is None:
                    continue
                here = [c for c in cands
                        if c.lines >= 1 and abs(c.shaft_hz / past[0] - 1) <= self.cluster_tol]
                if here:
                    won = (here[0], past[1])
                break
        if won is not None:
            c, src = won
            if r.locked and abs(r.shaft_hz / c.shaft_hz - 1) <= self.cluster_tol:
                r.source = f'comb+{src}'        # the modulation agrees with the comb's lock
                return r
            unc = c.resolution if math.isfinite(c.resolution) else float('nan')
            return TachoLessResult(c.shaft_hz, 'locked', r.candidates, r.windows_used,
                                   r.margin, float(unc), f'comb+{src}')
        if m is None:
            return r
        if r.locked:
            u_r = max(r.uncertainty if math.isfinite(r.uncertainty) else 0.0, self.cluster_tol)
            if abs(r.shaft_hz / m.shaft_hz - 1) <= m.uncertainty + u_r:
                r.source = f'comb+{m.source}'
                return r
            if any(abs(r.shaft_hz / e.shaft_hz - 1) <= e.uncertainty + u_r for e in ms):
                return r            # the comb's lock has a modulation pattern of its own
            if self._cage_rate_of(m, r.shaft_hz, u_r):
                return r            # the pattern is a ball fault's cage modulation there
        self._mod[-1] = (m.shaft_hz, m.source)
        return TachoLessResult(m.shaft_hz, 'locked', r.candidates, r.windows_used, r.margin,
                               m.uncertainty, f'{m.source} sidebands')

    def _cage_rate_of(self, m: 'ModulationEstimate', shaft_hz: float, u: float) -> bool:
        """Whether a pattern read as shaft-rate sidebands ('BPFI') is spaced at the cage
        rate of ``shaft_hz`` [Hz] instead (FTF x shaft, the cage 0..CAGE_SLIP slower, to the
        pattern's and ``u``'s relative uncertainty): 2 x BSF with its FTF sidebands, a ball
        fault at that speed, which the BPFI reading takes for a shaft at ~0.4 x the speed."""
        ftf = (self.fault_orders or {}).get('FTF')
        if m.source != 'BPFI' or not ftf or not math.isfinite(m.spacing_hz) or shaft_hz <= 0:
            return False
        lo = ftf * shaft_hz * (1.0 - CAGE_SLIP[1]) * (1.0 - m.uncertainty - u)
        hi = ftf * shaft_hz * (1.0 - CAGE_SLIP[0]) * (1.0 + m.uncertainty + u)
        return lo <= m.spacing_hz <= hi

    def _modulation_alone(self, env):
        """``(best, all)``: the one distinct speed with the most modulation pattern lines
        in this window (:func:`modulation_estimates`), or None (none, or a tie), and every
        pattern found."""
        if not env or not self.fault_orders:
            return None, []
        dfe, se, ses = env[0]
        ms = modulation_estimates(dfe, se, ses, self.fault_orders, self.f_min_hz,
                                  self.f_max_hz, self.cluster_tol)
        if not ms or (len(ms) > 1 and ms[1].lines == ms[0].lines):
            return None, ms
        return ms[0], ms

    def _modulation_winner(self, cands, r, env):
        """(candidate, source) of the one distinct speed whose fault modulation explains the
        most sidebands (>= MIN_SIDEBANDS) in this window, or None."""
        if not env or not self.fault_orders:
            return None
        hyp = [c for c in cands if c.lines >= 1]
        # the pooled best too, if its newest member had a line of its own (a comb that
        # never had one is only the comb's best guess inside some modulation's range)
        if r.candidates and r.candidates[0].lines >= 1 and all(
                abs(r.candidates[0].shaft_hz / c.shaft_hz - 1) > self.cluster_tol for c in hyp):
            hyp.append(r.candidates[0])
        if not hyp:
            return None
        dfe, se = env[0][:2]
        sup = [(c, *modulation_support(c.shaft_hz, dfe, se, self.fault_orders)) for c in hyp]
        top = max(n for _, _, n in sup)
        winners = [(c, src) for c, src, n in sup if n == top]
        if top < self.MIN_SIDEBANDS or any(abs(w[0].shaft_hz / winners[0][0].shaft_hz - 1)
                                           > self.cluster_tol
                                           for w in winners[1:]):
            return None
        return winners[0]

    def _pool(self) -> TachoLessResult:
        # cluster: [hz of the newest member, total score, comb sum, explained sum, [member hz],
        #           lines in the newest member, most lines in a member, resolution of the newest]
        clusters: list = []
        for w in self._windows:      # oldest first: a newer window's
                                     # refined value replaces an older one
            seen = set()
            for c in w:              # best first within a window
                for ic, cl in enumerate(clusters):
                    if abs(c.shaft_hz / cl[0] - 1) <= self.cluster_tol:
                        if ic in seen:
                            break    # a window counts once per cluster (its best member)
                        seen.add(ic)
                        cl[0] = c.shaft_hz
                        cl[1] += c.score
                        cl[2] += c.comb
                        cl[3] += c.explained
                        cl[4].append(c.shaft_hz)
                        cl[5] = c.lines
                        cl[6] = max(cl[6], c.lines)
                        cl[7] = c.resolution
                        break
                else:
                    seen.add(len(clusters))
                    clusters.append([c.shaft_hz, c.score, c.comb, c.explained, [c.shaft_hz],
                                     c.lines, c.lines, c.resolution])
        nw = len(self._windows)
        if not clusters:
            return TachoLessResult(0.0, 'uncertain', [], nw, 0.0)
        clusters.sort(key=lambda cl: cl[1], reverse=True)
        # the median over the windows of a hypothesis: one window's refinement off by a
        # fraction of a bin does not move the speed used
        pooled = [SpeedCandidate(float(np.median(cl[4])), cl[2] / nw, cl[3] / nw, cl[1] / nw,
                                 cl[5], cl[7])
                  for cl in clusters]
        best = pooled[0]
        others = [c.score for c in pooled[1:]]
        margin = best.score / max(others) if others and max(others) > 0 else float('inf')
        # the latest window must not contradict the pooled best: its own best, if it is
        # another speed with clear harmonics, beats what it gives the pooled best
        latest = self._windows[-1]
        mine = [c for c in latest if abs(c.shaft_hz / best.shaft_hz - 1) <= self.cluster_tol]
        contradicted = bool(latest) and not mine and latest[0].lines >= self.min_lines
        if mine and latest and latest[0] is not mine[0]:
            contradicted = (latest[0].lines >= self.min_lines
                            and latest[0].score > mine[0].score * self.min_margin)
        clear = clusters[0][6] >= self.min_lines          # seen with clear
                                                          # harmonics in some window
        state = ('locked' if (margin >= self.min_margin and clear and not contradicted)
                 else 'uncertain')
        # how sure: the refinement's own error, or the spread of the pooled window values
        # about the median reported, whichever is larger
        spread = float(np.max(np.abs(np.asarray(clusters[0][4]) / best.shaft_hz - 1.0)))
        unc = max(spread, best.resolution) if math.isfinite(best.resolution) else spread
        return TachoLessResult(best.shaft_hz, state, pooled, nw, float(margin), float(unc))
