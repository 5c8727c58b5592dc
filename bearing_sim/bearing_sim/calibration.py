"""Fit a rig's structural path and noise to a healthy recording of that rig (no ROS).

What a housing accelerometer sees is modelled (:mod:`bearing_sim.rig.housing`) as the
sources at the housing -- the bearing's outer ring and the drivetrain, plus broadband
structure-borne noise -- filtered by the housing transmissibility, plus the sensor's
electrical noise. As power spectral densities [(m/s^2)^2/Hz]:

    S(f) = |T(f)|^2 (g^2 S_src(f) + N_s H(f)) + N_e,
    T(s) = 1 - sum_i p_i s^2 / (s^2 + 2 zeta_i w_i s + w_i^2),

with ``S_src`` the PSD of the simulated source at the housing with a flat path (the
rig's bearing and drivetrain, no noise), ``g`` a path gain, ``N_s`` the structure-borne
and ``N_e`` the electrical noise (both white; ``N_s`` optionally through a second-order
high-pass, ``|H(f)|^2 = (f/f_c)^4 / (1 + (f/f_c)^4)``: a machine's
structure-borne noise has little acceleration at low frequency, and a white ``N_s`` would
bury the shaft harmonics there; :func:`fit_noise_highpass`), and the modes ``(f_i, zeta_i, p_i)``:
natural frequency [Hz], damping ratio, participation (effective-mass share).

With the bearing's path held (``bearing_modes``, a rig file's ``noise_modes``), the
structure-borne noise takes a path of its own:

    S(f) = |T_b(f)|^2 g^2 S_src(f) + |T(f)|^2 N_s H(f) + N_e,

``T_b`` as the rig file has it and ``T`` fitted. A healthy record shows the bearing only
where it stands over the floor; elsewhere one path for both gives the bearing the shape
the fit needs for the noise (a CWRU drive end's: a mode at 640 Hz with 75 % participation, which
takes 6 dB off every impact at the 3.4 kHz block mode: docs/match.md).

:func:`fit_path` finds these from the PSD of a healthy real record:

1. both spectra are smoothed by a running median of their logarithm over
   ``smooth_hz`` (:func:`log_median`, 150 Hz by default): lines narrower than about half of it
   (shaft harmonics, electrical interference, e.g. the CWRU healthy record's 4.14 kHz line with
   its +/- 120 Hz sidebands) are not structure and would pull a mode onto them. They are
   reported separately (:func:`narrow_lines`);
2. start (modal peak picking): the largest peaks of the smoothed real PSD by prominence,
   damping from each peak's half-power bandwidth ``zeta = df_3dB / (2 f)``, participation
   from its height over the base level (``|T| ~ p / (2 zeta)`` at the peak), ``N_s`` from
   the level below the first mode, ``N_e`` from the level at the top of the band;
3. refinement: :func:`scipy.optimize.least_squares` on the difference of the natural
   logarithms of model and smoothed real PSD over the band (log: the spectrum spans
   several decades and a dB error matters the same in each), soft-L1 loss (what the
   median did not remove is an outlier, not a reason to move a mode), frequencies within
   +/- 15 % of their start, damping 0.002-0.3, participations summing to at most 1
   (a penalty residual), gain held near 1 by a prior (a healthy record seldom shows
   the bearing above the noise, so the gain is otherwise poorly determined); the
   electrical noise may be held at the sensor's datasheet value.

Lines locked to the shaft (:func:`order_lines`): the healthy record's peaks at ``k f_r``
(``k = 1..N``) standing over their local floor, on a finer PSD (:data:`ORDER_BIN_HZ`: the
shaft rate of a 1800 rpm machine is 30 Hz, three 10 Hz bins); and a narrow line whose
frequency follows the speed between two records at different speeds (:func:`follows_speed`)
is an order too, ``f / f_r`` (a non-integer one: a motor order), not a fixed tonal line.

Peak picking alone biases damping where modes overlap (the half-power points of one
mode sit on the skirt of the next); least squares alone from a poor start settles in a
local minimum (several modes on one peak). Together: the start is near, the fit exact.

References
----------
D. J. Ewins, *Modal Testing: Theory, Practice and Application*, 2nd ed., Research
Studies Press 2000, Sec. 4.3 (peak picking, half-power bandwidth).
R. B. Randall, *Vibration-based Condition Monitoring*, Wiley 2011, Sec. 3.6 (base
excitation transmissibility).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import List, Optional, Sequence, Tuple

import numpy as np
from scipy import ndimage, optimize, signal

__all__ = ['PathFit', 'transmissibility', 'model_psd', 'log_median', 'narrow_lines', 'pick_modes',
           'fit_path', 'white_rms', 'white_psd', 'record_psd', 'flat_path', 'PSD_BIN_HZ',
           'ORDER_BIN_HZ', 'line_at', 'order_lines', 'follows_speed',
           'fit_noise_highpass']

#: Resolution of :func:`record_psd` [Hz]: fine enough for modes with half-power bands >= ~50 Hz,
#: coarse enough to average a few-second record over tens of segments.
PSD_BIN_HZ = 10.0


@dataclass
class PathFit:
    """A fitted structural path and noise (SI units)."""

    modes_hz: List[float]
    damping: List[float]
    participation: List[float]
    gain: float
    structural_noise_psd: float          # N_s [(m/s^2)^2/Hz], white, at the housing
    electrical_noise_psd: float          # N_e [(m/s^2)^2/Hz], white, at the sensor
    band_hz: Tuple[float, float] = (0.0, 0.0)
    # rms of 10 log10(model / smoothed real) over the band [dB]
    rms_error_db: float = float('nan')
    # narrow lines (f [Hz], rms [m/s^2])
    lines: List[Tuple[float, float]] = field(default_factory=list)
    start: Optional['PathFit'] = None    # the peak-picking start
    noise_highpass_hz: float = 0.0       # f_c of H(f) [Hz]; 0: N_s white
    # the bearing's own path (modes_hz, damping, participation), held: then the fitted modes are
    # the structure-borne noise's path (a rig file's noise_modes); None: one path for both
    bearing_modes: Optional[Tuple[Tuple[float, ...], Tuple[float, ...], Tuple[float, ...]]] = None

    def as_dict(self) -> dict:
        d = {'modes_hz': [float(v) for v in self.modes_hz],
             'damping': [float(v) for v in self.damping],
             'participation': [float(v) for v in self.participation], 'gain': float(self.gain),
             'structural_noise_psd_m2_s4_hz': float(self.structural_noise_psd),
             'electrical_noise_psd_m2_s4_hz': float(self.electrical_noise_psd),
             'band_hz': [float(v) for v in self.band_hz], 'rms_error_db': float(self.rms_error_db),
             'lines': [[float(a), float(b)] for a, b in self.lines],
             'noise_highpass_hz': float(self.noise_highpass_hz)}
        if self.bearing_modes is not None:
            d['bearing_modes'] = [[float(v) for v in m] for m in self.bearing_modes]
        return d

    def bearing_transmissibility(self, f_hz) -> np.ndarray:
        """``|T(f)|^2`` the bearing and the shaft's lines pass [-]: the held bearing path's, or
        the fitted one's."""
        return transmissibility(f_hz, *(self.bearing_modes if self.bearing_modes is not None
                                        else (self.modes_hz, self.damping, self.participation)))


def record_psd(x, fs_hz: float, bin_hz: float = PSD_BIN_HZ) -> Tuple[np.ndarray, np.ndarray]:
    """Welch PSD of a mean-free record with ``bin_hz`` [Hz] bins (Hann, half overlap; default
    :data:`PSD_BIN_HZ`; a finer one keeps the shaft harmonics of a slow machine out of the
    running median the fit compares with, at the cost of fewer averages; :data:`ORDER_BIN_HZ`
    for lines). A record shorter than one segment gets one segment of its length.

    Returns
    -------
    f_hz : ndarray
        Frequencies [Hz].
    psd : ndarray
        One-sided PSD [(m/s^2)^2/Hz].
    """
    x = np.asarray(x, dtype=float)
    return signal.welch(x - x.mean(), fs_hz, nperseg=min(int(round(fs_hz / bin_hz)), x.size))


#: Resolution of :func:`record_psd` for lines [Hz]: separates the harmonics of a slow shaft and
#: a line that moves with a 1 % speed change (2 Hz at 160 Hz) from one that stays.
ORDER_BIN_HZ = 0.25


def line_at(f_hz, psd, hz: float, search_hz: float, floor_hz: float = 20.0,
            ) -> Tuple[float, float, float]:
    """The largest line within ``hz +- search_hz`` [Hz]: (its frequency [Hz], rms [m/s^2], height
    over the local floor [dB]).

    The floor is the median PSD within ``+- floor_hz``; the rms is the power of the peak bin and
    two on each side (a Hann window's main lobe) over that floor, ``sqrt(sum (P - floor) df)``.
    """
    f = np.asarray(f_hz, dtype=float)
    p = np.asarray(psd, dtype=float)
    df = float(f[1] - f[0])
    sel = np.flatnonzero(np.abs(f - hz) <= max(search_hz, df))
    if sel.size == 0:
        return float(hz), 0.0, -math.inf
    j = int(sel[np.argmax(p[sel])])
    near = np.abs(f - f[j]) <= floor_hz
    floor = float(np.median(p[near]))
    power = float(np.sum(p[max(0, j - 2):j + 3] - floor) * df)
    return float(f[j]), math.sqrt(max(power, 0.0)), 10 * math.log10(max(p[j], 1e-300) / max(
        floor, 1e-300))


def order_lines(f_hz, psd, shaft_hz: float, max_order: int = 10, over_db: float = 10.0,
                rel_tol: float = 0.005) -> List[Tuple[int, float, float]]:
    """The harmonics ``k f_r`` (``k = 1..max_order``) standing ``over_db`` [dB] over their floor.

    Parameters
    ----------
    f_hz, psd : ndarray
        A fine PSD (:func:`record_psd` with :data:`ORDER_BIN_HZ`) [Hz], [(m/s^2)^2/Hz].
    shaft_hz : float
        The record's shaft rate [Hz].
    max_order : int
        Highest harmonic looked at.
    over_db : float
        Least height of a line over its floor [dB].
    rel_tol : float
        Search window ``+- rel_tol k f_r`` (a stated speed is good to a few rpm; at least one bin).

    Returns
    -------
    list of (int, float, float)
        (order k, frequency [Hz], rms [m/s^2]) of each line found.
    """
    out = []
    for k in range(1, max_order + 1):
        hz, rms, db = line_at(f_hz, psd, k * shaft_hz, rel_tol * k * shaft_hz)
        if db >= over_db and rms > 0:
            out.append((k, hz, rms))
    return out


def follows_speed(hz: float, f_b, psd_b, speed_ratio: float, over_db: float = 10.0,
                  ) -> Optional[bool]:
    """Whether the line at ``hz`` [Hz] of one record follows the shaft speed in another.

    Record B (PSD ``f_b``, ``psd_b``) turns ``speed_ratio`` times as fast: a shaft-locked line
    sits at ``hz * speed_ratio`` there, a fixed one at ``hz``. The largest line of B from 1 %
    below the lower of the two to 1 % above the higher decides: True when it stands at the
    moved frequency, False when at ``hz`` (within 0.2 % + one bin, and a quarter of their
    distance), None when it is elsewhere, stands less than ``over_db`` over its floor, or the
    two frequencies are less than four bins apart (the records cannot tell).
    """
    f = np.asarray(f_b, dtype=float)
    df = float(f[1] - f[0])
    moved = hz * speed_ratio
    if abs(moved - hz) < 4 * df:
        return None
    lo, hi = min(hz, moved), max(hz, moved)
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo) + 0.01 * hi
    peak, _, db = line_at(f, psd_b, centre, half)
    if db < over_db:
        return None
    tol = min(0.25 * (hi - lo), 0.002 * hi + df)
    if abs(peak - moved) <= tol:
        return True
    if abs(peak - hz) <= tol:
        return False
    return None


def fit_noise_highpass(f_hz, real_psd, source_psd, fit: PathFit, band_hz: Tuple[float, float],
                       smooth_hz: float = 20.0) -> float:
    """Corner ``f_c`` [Hz] of the structure-borne noise's high-pass, the rest of ``fit`` held.

    Minimises the rms of ``ln(model / real)`` over ``band_hz`` on running medians over
    ``smooth_hz`` (a fine PSD, e.g. 1 Hz bins: the median of 10 Hz bins over 150 Hz below a few
    hundred Hz is mostly the shaft harmonics, not the floor under them), ``f_c`` from 5 Hz to
    2 kHz.

    Parameters
    ----------
    f_hz, real_psd, source_psd : ndarray
        Frequencies [Hz], the real record's and the flat-path source's PSD [(m/s^2)^2/Hz].
    fit : PathFit
        The fitted path (modes, gain, noise levels).
    band_hz : (float, float)
        Band [Hz] of the comparison (below the path's modes).
    """
    import dataclasses
    f = np.asarray(f_hz, dtype=float)
    sel = (f >= band_hz[0]) & (f < band_hz[1])
    if sel.sum() < 16:
        raise ValueError(f'noise high-pass band [{band_hz[0]:g}, {band_hz[1]:g}] Hz holds '
                         f'{int(sel.sum())} bins; give a lower band edge or a finer PSD')
    real = log_median(f, real_psd, smooth_hz)[sel]
    src = np.asarray(source_psd, dtype=float)
    src = (log_median(f, src, smooth_hz) if np.any(src > 0) else src)[sel]

    def cost(log_fc):
        trial = dataclasses.replace(fit, noise_highpass_hz=math.exp(log_fc))
        return float(np.mean(np.log(model_psd(f[sel], src, trial) / real) ** 2))

    sol = optimize.minimize_scalar(cost, bounds=(math.log(5.0), math.log(2000.0)),
                                   method='bounded')
    return float(math.exp(sol.x))


def flat_path(path):
    """The same sensor position with a flat path: ``T = 1`` (one mode of participation 0), bearing
    gain 1, no structure-borne noise, none of the path's own order lines (they are fitted); the
    drivetrain lines as ``path`` has them. What the
    housing sees of the rig's sources before a path shapes them (the ``S_src`` of the module doc).

    Parameters
    ----------
    path : bearing_sim.rig.chain.StructuralPath
    """
    import dataclasses
    return dataclasses.replace(path, modes_hz=(1000.0,), damping=(0.05,), participation=(0.0,),
                               bearing_gain=1.0, structural_noise_m_s2=0.0, orders=(),
                               noise_modes=None)


def white_rms(psd: float, fs_hz: float) -> float:
    """Rms [m/s^2] of white noise of one-sided PSD ``psd`` [(m/s^2)^2/Hz] sampled at ``fs_hz``
    [Hz]."""
    return math.sqrt(psd * 0.5 * fs_hz)


def white_psd(rms_m_s2: float, fs_hz: float) -> float:
    """One-sided PSD [(m/s^2)^2/Hz] of white noise of rms ``rms_m_s2`` [m/s^2] at ``fs_hz``
    [Hz]."""
    return rms_m_s2 ** 2 / (0.5 * fs_hz)


def transmissibility(f_hz, modes_hz: Sequence[float], damping: Sequence[float],
                     participation: Sequence[float]) -> np.ndarray:
    """``|T(j 2 pi f)|^2`` of the housing (the formula of the module doc) [-].

    Parameters
    ----------
    f_hz : array_like
        Frequencies [Hz].
    modes_hz, damping, participation : sequences of float
        Natural frequencies [Hz], damping ratios [-], participations [-].
    """
    s = 2j * math.pi * np.asarray(f_hz, dtype=float)
    t = np.ones_like(s)
    for f, z, p in zip(modes_hz, damping, participation):
        w = 2 * math.pi * f
        t = t - p * s * s / (s * s + 2 * z * w * s + w * w)
    return np.abs(t) ** 2


def model_psd(f_hz, source_psd, fit: PathFit) -> np.ndarray:
    """The PSD of the module doc for a path ``fit`` and a source PSD [(m/s^2)^2/Hz]."""
    f = np.asarray(f_hz, dtype=float)
    t2 = transmissibility(f, fit.modes_hz, fit.damping, fit.participation)
    ns = fit.structural_noise_psd
    if fit.noise_highpass_hz > 0:
        q = (f / fit.noise_highpass_hz) ** 4
        ns = ns * q / (1.0 + q)
    src = fit.gain ** 2 * np.asarray(source_psd, dtype=float)
    if fit.bearing_modes is not None:           # two paths: the source's, held, and the noise's
        return fit.bearing_transmissibility(f) * src + t2 * ns + fit.electrical_noise_psd
    return t2 * (src + ns) + fit.electrical_noise_psd


def _bins(f_hz, width_hz: float) -> int:
    df = float(f_hz[1] - f_hz[0])
    return max(3, int(round(width_hz / df)) | 1)          # odd


def log_median(f_hz, psd, smooth_hz: float = 150.0) -> np.ndarray:
    """Running median of ``ln(psd)`` over ``smooth_hz`` [Hz], returned as a PSD (same unit).

    Lines narrower than about ``smooth_hz / 2`` disappear; broad resonances stay.
    """
    p = np.maximum(np.asarray(psd, dtype=float), 1e-300)
    return np.exp(ndimage.median_filter(np.log(p), size=_bins(f_hz, smooth_hz), mode='nearest'))


def narrow_lines(f_hz, psd, smooth_hz: float = 150.0, over_db: float = 10.0,
                 band_hz: Optional[Tuple[float, float]] = None) -> List[Tuple[float, float]]:
    """Lines standing ``over_db`` [dB] over the running log median: (frequency [Hz], rms [m/s^2]).

    The rms of a line is the power of its contiguous bins above the median, less the
    median under them (``sum (P - P_med) df``), so a line's rms adds to the smooth part's.
    """
    f = np.asarray(f_hz, dtype=float)
    p = np.asarray(psd, dtype=float)
    med = log_median(f, p, smooth_hz)
    df = float(f[1] - f[0])
    above = p > med * 10 ** (over_db / 10)
    if band_hz is not None:
        above &= (f >= band_hz[0]) & (f < band_hz[1])
    lab, n = ndimage.label(above)
    out = []
    for i in range(1, n + 1):
        k = np.flatnonzero(lab == i)
        lo, hi = max(0, k[0] - 1), min(f.size, k[-1] + 2)   # the line's skirts
        power = float(np.sum(p[lo:hi] - med[lo:hi]) * df)
        if power > 0:
            out.append((float(f[k[np.argmax(p[k])]]), math.sqrt(power)))
    return out


def pick_modes(f_hz, psd_smooth, max_modes: int = 4, min_prominence_db: float = 6.0,
               band_hz: Optional[Tuple[float, float]] = None,
               ) -> Tuple[List[float], List[float], List[float]]:
    """Modal peak picking on a smoothed PSD: (frequencies [Hz], damping ratios, peak over base
    [-]).

    The ``max_modes`` most prominent peaks (``min_prominence_db`` at least) in ``band_hz``;
    damping from the half-power (-3 dB) width of each peak, ``zeta = df / (2 f)``; the
    height is the peak's PSD over the lower of its two bases (the prominence's reference),
    as a power ratio.
    """
    f = np.asarray(f_hz, dtype=float)
    lp = 10 * np.log10(np.maximum(np.asarray(psd_smooth, dtype=float), 1e-300))
    sel = np.ones(f.size, bool) if band_hz is None else (f >= band_hz[0]) & (f < band_hz[1])
    idx = np.flatnonzero(sel)
    pk, props = signal.find_peaks(lp[idx], prominence=min_prominence_db)
    if pk.size == 0:
        return [], [], []
    order = np.argsort(props['prominences'])[::-1][:max_modes]
    pk, prom = pk[order], props['prominences'][order]
    widths = np.array([signal.peak_widths(lp[idx], [q], rel_height=3.0 / max(pr, 3.0))[0][0]
                       for q, pr in zip(pk, prom)])
    df = float(f[1] - f[0])
    fr = f[idx][pk]
    zeta = np.clip(widths * df / (2 * fr), 0.002, 0.3)
    srt = np.argsort(fr)
    return list(fr[srt]), list(zeta[srt]), list((10 ** (prom / 10))[srt])


def _unpack(x, k: int):
    return (np.exp(x[:k]), np.exp(x[k:2 * k]), x[2 * k:3 * k], math.exp(x[3 * k]),
            math.exp(x[3 * k + 1]), math.exp(x[3 * k + 2]))


def fit_path(f_hz, real_psd, source_psd, band_hz: Tuple[float, float], max_modes: int = 4,
             smooth_hz: float = 150.0, min_prominence_db: float = 6.0, gain_prior: float = 1.0,
             electrical_noise_psd: Optional[float] = None,
             bearing_modes=None) -> PathFit:
    """Fit modes, gain and noise so that :func:`model_psd` matches a healthy real PSD.

    Parameters
    ----------
    f_hz : array_like, shape (m,)
        Equally spaced frequencies [Hz] of both PSDs (Welch, one-sided).
    real_psd : array_like, shape (m,)
        PSD of the healthy real record [(m/s^2)^2/Hz].
    source_psd : array_like, shape (m,)
        PSD of the simulated healthy source at the housing, flat path, no noise
        [(m/s^2)^2/Hz] (zeros: a pure noise fit).
    band_hz : (float, float)
        Band of the fit [Hz]; keep it below the DAQ's anti-alias roll-off.
    max_modes : int
        Most modes fitted.
    smooth_hz : float
        Running-median width [Hz] (:func:`log_median`).
    min_prominence_db : float
        Smallest peak prominence [dB] that starts a mode.
    gain_prior : float
        Weight of the prior ``ln g = 0`` [-]: a gain off by a factor e costs as much as an
        rms log error of ``gain_prior`` nepers over the band. 1 by default: in a healthy
        record the bearing is mostly below the noise, so the data fix the gain only where
        the bearing's own lines or resonance stand out; elsewhere the model's outer-ring
        acceleration is taken as the housing's (gain 1).
    electrical_noise_psd : float, optional
        Hold ``N_e`` at this value [(m/s^2)^2/Hz] (the sensor's datasheet noise) instead of
        fitting it; a healthy record seldom shows the sensor's own floor.
    bearing_modes : (modes_hz, damping, participation), optional
        Hold the path the source passes (the bearing, the drivetrain and the shaft's lines) at
        these modes and fit the modes as the structure-borne noise's own path
        (``S = |T_b|^2 g^2 S_src + |T|^2 N_s H + N_e``; a rig file's ``noise_modes``). Where a
        healthy bearing lies below the record's floor -- most of the band, most of the time --
        the record cannot tell the bearing's path; one fitted path for both would take the
        noise's shape for the bearing's (docs/match.md).

    Returns
    -------
    PathFit
        With ``rms_error_db``, ``lines`` (narrow lines of the real PSD in the band) and
        ``start`` (the peak-picking start).

    Raises
    ------
    ValueError
        When the inputs do not fit together or the band holds no data.
    """
    f = np.asarray(f_hz, dtype=float)
    real = np.asarray(real_psd, dtype=float)
    src = np.asarray(source_psd, dtype=float)
    if not (f.ndim == 1 and real.shape == f.shape == src.shape and f.size > 8):
        raise ValueError(f'frequencies, real and source PSDs must be 1-D of one length > 8 '
                         f'(got {f.shape}, {real.shape}, {src.shape})')
    if not (np.all(np.isfinite(real)) and np.all(real >= 0) and np.all(np.isfinite(src))
            and np.all(src >= 0)):
        raise ValueError('PSDs must be finite and >= 0')
    lo, hi = band_hz
    sel = (f >= lo) & (f < hi)
    if sel.sum() < 16:
        raise ValueError(f'fit band [{lo:g}, {hi:g}] Hz holds {int(sel.sum())} bins of the '
                         f'spectrum (0..{f[-1]:g} Hz); give a band inside it with at least '
                         '16 bins')
    real_s = log_median(f, real, smooth_hz)
    src_s = log_median(f, src, smooth_hz) if np.any(src > 0) else src
    fb, rb, sb = f[sel], real_s[sel], src_s[sel]

    # start: peak picking
    fr, zeta, height = pick_modes(f, real_s, max_modes, min_prominence_db, (lo, hi))
    part = [min(0.9, 2 * z * math.sqrt(h)) for z, h in zip(zeta, height)]
    if sum(part) > 0.95:
        part = [p * 0.95 / sum(part) for p in part]
    first = fr[0] if fr else hi
    below = fb < 0.7 * first
    n_s = float(np.median(rb[below])) if below.sum() >= 4 else float(np.min(rb))
    n_e = float(np.median(rb[-max(4, rb.size // 20):])) * 0.3
    held = (None if bearing_modes is None
            else tuple(tuple(float(v) for v in m) for m in bearing_modes))
    start = PathFit(fr, zeta, part, 1.0, n_s, n_e, (lo, hi), bearing_modes=held)
    k = len(fr)

    x0 = np.concatenate(
        [np.log(fr), np.log(zeta), part, [0.0, math.log(n_s), math.log(max(n_e, 1e-30))]])
    lb = np.concatenate([np.log(np.array(fr) * 0.85), np.full(k, math.log(0.002)),
                         np.full(k, 1e-4),
                         [math.log(0.1), x0[3 * k + 1] - 12, x0[3 * k + 2] - 20]])
    ub = np.concatenate([np.log(np.array(fr) * 1.15), np.full(k, math.log(0.3)), np.ones(k),
                         [math.log(10.0), x0[3 * k + 1] + 12, x0[3 * k + 1] + 6]])
    fixed_ne = electrical_noise_psd is not None
    if fixed_ne:                               # held: a degenerate box around the value
        if not (math.isfinite(electrical_noise_psd) and electrical_noise_psd >= 0):
            raise ValueError(f'electrical_noise_psd {electrical_noise_psd!r}: must be a finite '
                             'number >= 0')
        x0[3 * k + 2] = math.log(max(electrical_noise_psd, 1e-300))
        lb[3 * k + 2], ub[3 * k + 2] = x0[3 * k + 2] - 1e-9, x0[3 * k + 2] + 1e-9
    else:
        x0 = np.clip(x0, lb + 1e-9, ub - 1e-9)
    x0[:3 * k + 2] = np.clip(x0[:3 * k + 2], lb[:3 * k + 2] + 1e-9, ub[:3 * k + 2] - 1e-9)
    lr = np.log(rb)

    def residual(x):
        m, z, p, g, ns, ne = _unpack(x, k)
        fit = PathFit(list(m), list(z), list(p), g, ns, ne, bearing_modes=held)
        r = np.log(model_psd(fb, sb, fit)) - lr
        return np.concatenate([r, [gain_prior * math.log(g) * math.sqrt(r.size),
                                   100.0 * max(0.0, float(np.sum(p)) - 1.0) * math.sqrt(r.size)]])

    sol = optimize.least_squares(residual, x0, bounds=(lb, ub), loss='soft_l1', f_scale=0.5,
                                 x_scale='jac')
    m, z, p, g, ns, ne = _unpack(sol.x, k)
    if fixed_ne:
        ne = float(electrical_noise_psd)
    if p.sum() > 1.0:
        p = p / p.sum()
    fit = PathFit(list(map(float, m)), list(map(float, z)), list(map(float, p)), float(g),
                  float(ns), float(ne), (lo, hi), start=start, bearing_modes=held)
    err = 10 * np.log10(model_psd(fb, sb, fit) / rb)
    fit.rms_error_db = float(np.sqrt(np.mean(err ** 2)))
    fit.lines = narrow_lines(f, real, smooth_hz, band_hz=(lo, hi))
    return fit
