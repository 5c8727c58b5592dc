"""Drive-motor speed profiles and the kinematics they imply for the monitored shaft.

A profile is the drive motor's angular speed as piecewise-linear knots (time [s],
speed [rad/s]) starting at profile time 0, held constant after the last knot. Between
knots the acceleration is constant, so speed, acceleration, angle (the exact integral,
piecewise quadratic) and the times at which the angle crosses given values (tachometer
pulses) are all closed-form: no numerical integration, no drift over hours.

Constant, ramp, steps and file sequences (YAML or CSV) all reduce to knots. The
presets of the seed's tests (Leturiondo et al. 2016, section 3) are YAML files in the
package's ``config/`` folder, installed to ``share/bearing_sim/config`` (see
:func:`config_dir`, :func:`preset_names`).

Units: s, rad, rad/s, rad/s^2 (REP-103); rpm only in files and parameters meant for
people, converted by :func:`rpm_to_rad_s`.
"""

from __future__ import annotations

import bisect
import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence, Tuple

import numpy as np
import yaml

from bearing_common.units import rpm_to_rad_s

from .gearbox import Gearbox

#: Ratio of the first gear stage of the SpectraQuest gearbox: motor speed / intermediate
#: (monitored) shaft speed (seed, section 3: motor 250 rpm -> shaft 100 rpm), from the
#: default gearbox's teeth (32/80): the one place it is defined.
SEED_FIRST_STAGE_RATIO = Gearbox().first_stage_ratio


def config_dir() -> Path:
    """The folder of the package's config files (rig.yaml, the presets).

    ``bearing_sim/config/`` of the source tree when this module runs from it (unit tests,
    tools), else the installed ``share/bearing_sim/config`` found through the ament index.
    """
    pkg_root = Path(__file__).resolve().parents[2]
    if (pkg_root / 'package.xml').is_file() and (pkg_root / 'config').is_dir():
        return pkg_root / 'config'
    from ament_index_python.packages import get_package_share_directory
    return Path(get_package_share_directory('bearing_sim')) / 'config'


class ProfileError(ValueError):
    """A speed profile is not valid; the message names the problem and the fix."""


@dataclass(frozen=True)
class SpeedProfile:
    """Piecewise-linear speed knots of one shaft, held constant after the last knot.

    Parameters
    ----------
    t_s : sequence of float
        Knot times [s], strictly increasing, first >= 0. Before the first knot the
        first speed holds.
    speed_rad_s : sequence of float
        Speeds at the knots [rad/s], finite and >= 0 (the rig's motor turns one way).
    description : str
        Human-readable origin (preset name, file).
    duration_s : float
        Intended length of the test [s] (0 = open-ended); informative only.
    """

    t_s: Tuple[float, ...]
    speed_rad_s: Tuple[float, ...]
    description: str = ''
    duration_s: float = 0.0

    def __post_init__(self):
        t = np.asarray(self.t_s, dtype=float)
        w = np.asarray(self.speed_rad_s, dtype=float)
        if t.ndim != 1 or t.size == 0 or t.shape != w.shape:
            raise ProfileError('a speed profile needs at least one knot, with as many times as '
                               f'speeds (got {t.size} times, {w.size} speeds)')
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(w))):
            raise ProfileError(f'speed profile {self.description!r}: times and speeds must be '
                               'finite numbers; remove NaN/inf entries')
        if t[0] < 0:
            raise ProfileError(f'speed profile {self.description!r}: first knot time is {t[0]} s; '
                               'profile times start at 0 s')
        if np.any(np.diff(t) <= 0):
            i = int(np.argmax(np.diff(t) <= 0))
            raise ProfileError(f'speed profile {self.description!r}: knot times must increase '
                               f'strictly (knot {i + 1} at {t[i + 1]} s follows {t[i]} s); give '
                               'a speed step a short transition time instead of two knots at '
                               'the same time')
        if np.any(w < 0):
            raise ProfileError(f'speed profile {self.description!r}: speed {w.min()} rad/s is '
                               'negative; speeds must be >= 0 (the rig turns in its nominal '
                               'direction)')
        # Pre-computed segment data: angle at each knot, acceleration of each segment.
        acc = np.diff(w) / np.diff(t) if t.size > 1 else np.zeros(0)
        ang = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t))]) + w[0] * t[0]
        object.__setattr__(self, '_t', t)
        object.__setattr__(self, '_w', w)
        object.__setattr__(self, '_a', np.concatenate([acc, [0.0]]))
        object.__setattr__(self, '_ang', ang)
        # the same as Python floats, for state() (a node evaluates one time 200 times a second)
        object.__setattr__(self, '_knots', (tuple(t.tolist()), tuple(w.tolist()),
                                            tuple(self._a.tolist()), tuple(ang.tolist())))

    # -- evaluation ---------------------------------------------------------------------
    def _segment(self, t):
        t = np.asarray(t, dtype=float)
        i = np.clip(np.searchsorted(self._t, t, side='right') - 1, 0, self._t.size - 1)
        return t, i

    def speed(self, t):
        """Speed [rad/s] at profile time(s) ``t`` [s]."""
        t, i = self._segment(t)
        tau = np.maximum(t - self._t[i], 0.0) if self._t.size else t
        before = t < self._t[0]
        return np.where(before, self._w[0], self._w[i] + self._a[i] * tau)

    def acceleration(self, t):
        """Angular acceleration [rad/s^2] at profile time(s) ``t`` [s] (right-continuous)."""
        t, i = self._segment(t)
        return np.where(t < self._t[0], 0.0, self._a[i])

    def angle(self, t):
        """Unwrapped angle [rad] since profile time 0 at time(s) ``t`` >= 0 [s] (exact
        integral)."""
        t, i = self._segment(t)
        tau = t - self._t[i]
        before = t < self._t[0]
        th = self._ang[i] + self._w[i] * tau + 0.5 * self._a[i] * tau ** 2
        return np.where(before, self._w[0] * t, th)

    def state(self, t: float) -> Tuple[float, float, float]:
        """(speed [rad/s], acceleration [rad/s^2], angle [rad]) at one profile time ``t`` >= 0 [s].

        The scalar form of :meth:`speed`, :meth:`acceleration` and :meth:`angle` (one segment
        lookup, no arrays): equal to them to the last bit.
        """
        ts, ws, acc, ang = self._knots
        t = float(t)
        if t < ts[0]:
            return ws[0], 0.0, ws[0] * t
        i = bisect.bisect_right(ts, t) - 1
        tau = t - ts[i]
        return ws[i] + acc[i] * tau, acc[i], ang[i] + ws[i] * tau + 0.5 * acc[i] * tau ** 2

    def time_at_angle(self, theta):
        """Earliest time(s) [s] at which the angle reaches ``theta`` [rad]; inf if never.

        Solves the piecewise quadratic angle law in closed form with the cancellation-free
        root ``tau = 2 d / (w + sqrt(w^2 + 2 a d))``.
        """
        theta = np.atleast_1d(np.asarray(theta, dtype=float))
        out = np.full(theta.shape, np.inf)
        # Part before the first knot: constant speed w0 from t=0.
        ang0 = self._w[0] * self._t[0]
        pre = theta <= ang0
        if np.any(pre):
            out[pre] = np.where(self._w[0] > 0, theta[pre] / max(self._w[0], 1e-300), np.inf)
            out[pre & (theta <= 0)] = 0.0
        rest = ~pre
        if np.any(rest):
            th = theta[rest]
            i = np.clip(np.searchsorted(self._ang, th, side='left') - 1, 0, self._t.size - 1)
            d = th - self._ang[i]
            w = self._w[i]
            a = self._a[i]
            disc = np.maximum(w * w + 2.0 * a * d, 0.0)
            den = w + np.sqrt(disc)
            with np.errstate(divide='ignore', invalid='ignore'):
                tau = np.where(den > 0, 2.0 * d / den, np.inf)
            out[rest] = self._t[i] + tau
        return out

    def pulse_times(self, t_from, t_to, pulses_per_revolution=1):
        """Tachometer pulses in the half-open interval (t_from, t_to] [s].

        Pulse ``k`` happens when the angle crosses ``2 pi k / pulses_per_revolution``;
        pulse 0 is at profile time 0 and belongs to the first interval whose ``t_from < 0``.

        Returns
        -------
        first_index : int
            Index of the first returned pulse (the running pulse count).
        times : ndarray
            Pulse times [s], increasing.
        """
        step = 2.0 * math.pi / int(pulses_per_revolution)
        th_a = float(self.angle(max(t_from, 0.0))) if t_from >= 0 else -1.0
        th_b = float(self.angle(t_to))
        k0 = 0 if t_from < 0 else int(math.floor(th_a / step + 1e-12)) + 1
        k1 = int(math.floor(th_b / step + 1e-12))
        if k1 < k0:
            return k0, np.zeros(0)
        ks = np.arange(k0, k1 + 1)
        times = self.time_at_angle(ks * step)
        keep = (times > t_from) & (times <= t_to + 1e-12)
        ks, times = ks[keep], times[keep]
        return (int(ks[0]) if ks.size else k0), times

    def scaled(self, factor: float, description: str = '') -> 'SpeedProfile':
        """The same profile with every speed multiplied by ``factor`` (a gear ratio)."""
        return SpeedProfile(tuple(self._t), tuple(self._w * float(factor)),
                            description or self.description, self.duration_s)


# -- builders ---------------------------------------------------------------------------
def constant_profile(motor_rpm: float) -> SpeedProfile:
    """Constant motor speed ``motor_rpm`` [rpm] from time 0."""
    return SpeedProfile((0.0,), (float(rpm_to_rad_s(motor_rpm)),), f'constant {motor_rpm} rpm')


def ramp_profile(start_rpm: float, end_rpm: float, duration_s: float,
                 delay_s: float = 0.0) -> SpeedProfile:
    """Hold ``start_rpm`` for ``delay_s``, then change linearly to ``end_rpm`` in ``duration_s``
    [s]."""
    if not duration_s > 0:
        raise ProfileError(f'ramp duration is {duration_s} s; it must be > 0')
    if not delay_s >= 0:
        raise ProfileError(f'ramp delay is {delay_s} s; it must be >= 0')
    t = ([0.0] if delay_s > 0 else []) + [delay_s, delay_s + duration_s]
    w = ([start_rpm] if delay_s > 0 else []) + [start_rpm, end_rpm]
    return SpeedProfile(tuple(t), tuple(rpm_to_rad_s(w)),
                        f'ramp {start_rpm} -> {end_rpm} rpm in {duration_s} s',
                        delay_s + duration_s)


def steps_profile(steps_rpm: Sequence[float], step_duration_s: float,
                  transition_s: float) -> SpeedProfile:
    """Speed steps: each of ``steps_rpm`` holds for ``step_duration_s`` [s]; the change to the
    next one is a linear ramp of ``transition_s`` [s] at the start of its step."""
    steps = [float(s) for s in steps_rpm]
    if not steps:
        raise ProfileError('steps profile needs at least one speed in steps_rpm')
    if not step_duration_s > 0:
        raise ProfileError(f'step duration is {step_duration_s} s; it must be > 0')
    if not (0 < transition_s < step_duration_s):
        raise ProfileError(f'step transition is {transition_s} s; it must be > 0 and shorter '
                           f'than the step duration ({step_duration_s} s)')
    t, w = [0.0], [steps[0]]
    for i, s in enumerate(steps[1:], start=1):
        t += [i * step_duration_s, i * step_duration_s + transition_s]
        w += [steps[i - 1], s]
    return SpeedProfile(tuple(t), tuple(rpm_to_rad_s(w)), f'steps {steps} rpm',
                        len(steps) * step_duration_s)


def _knots_from_rows(rows: Iterable, where: str) -> Tuple[list, list]:
    t, w = [], []
    for n, row in enumerate(rows):
        try:
            ti, ri = float(row[0]), float(row[1])
        except (TypeError, ValueError, IndexError):
            raise ProfileError(
                f'{where}: row {n + 1} is {row!r}; each knot is [time_s, motor_rpm]') from None
        t.append(ti)
        w.append(ri)
    return t, w


def load_profile_file(path) -> SpeedProfile:
    """Read a motor speed sequence from a YAML or CSV file.

    YAML: ``motor_rpm: [[time_s, rpm], ...]`` (optional ``description``, ``duration_s``).
    CSV: a header ``time_s,motor_rpm`` and one knot per row.
    """
    p = Path(path)
    if not p.is_file():
        raise ProfileError(f'speed profile file {str(p)!r} does not exist; give a YAML or CSV '
                           f'path or a preset name ({", ".join(preset_names())})')
    if p.suffix.lower() in ('.yaml', '.yml'):
        try:
            doc = yaml.safe_load(p.read_text(encoding='utf-8'))
        except yaml.YAMLError as exc:
            raise ProfileError(f'{p}: not valid YAML ({exc})') from None
        if not isinstance(doc, dict) or 'motor_rpm' not in doc:
            raise ProfileError(f'{p}: a profile YAML needs a key motor_rpm: [[time_s, rpm], ...]')
        t, w = _knots_from_rows(doc['motor_rpm'] or [], str(p))
        desc, dur = str(doc.get('description', p.stem)), float(doc.get('duration_s', 0.0))
    elif p.suffix.lower() == '.csv':
        with open(p, newline='', encoding='utf-8') as f:
            rows = [r for r in csv.reader(f) if r and not r[0].lstrip().startswith('#')]
        if rows and rows[0][0].strip().lower() in ('time_s', 't', 'time'):
            rows = rows[1:]
        t, w = _knots_from_rows(rows, str(p))
        desc, dur = p.stem, 0.0
    else:
        raise ProfileError(f'{p}: unknown profile file type {p.suffix!r}; use .yaml or .csv')
    if not t:
        raise ProfileError(f'{p}: no knots; give at least one [time_s, motor_rpm]')
    if not all(math.isfinite(x) for x in w) or min(w) < 0:
        raise ProfileError(f'{p}: motor speeds must be finite and >= 0 rpm')
    return SpeedProfile(tuple(t), tuple(rpm_to_rad_s(w)), desc, dur)


def preset_names() -> list:
    """Names of the bundled profile presets (``config/<name>.yaml`` with a ``motor_rpm`` key)."""
    names = []
    for p in sorted(config_dir().glob('*.yaml')):
        try:
            doc = yaml.safe_load(p.read_text(encoding='utf-8'))
        except yaml.YAMLError:
            continue
        if isinstance(doc, dict) and 'motor_rpm' in doc:
            names.append(p.stem)
    return names


def load_preset(name: str) -> SpeedProfile:
    """The bundled motor profile ``name`` (see :func:`preset_names`)."""
    if name not in preset_names():
        raise ProfileError(f'unknown speed profile preset {name!r}; valid presets: '
                           f'{", ".join(preset_names())}')
    return load_profile_file(config_dir() / f'{name}.yaml')
