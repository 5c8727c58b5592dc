"""The rig's signal chain: from the bearing's outer-ring acceleration to the published streams.

Per block, at the rig's internal rate (the bearing model's output rate, 51.2 kHz by default)::

    bearing outer ring (x, y)  ----+  per structural path (sensor position):
    shaft harmonics, gear meshes --+--> gains, housing modes (x, y, z) --> accelerometer -->
                                                                                     DAQ filter
    broadband structural noise ----+    (transmissibility)                (per stream)
                                                                                     + decimation
                                                                                     -> stream rate

The bearing acceleration comes from :mod:`bearing_sim.model` (passed in by the caller, so
this module has no dependency on how it is computed). The DAQ filter delays every stream
by the same ``lookahead_s``; the caller runs the sources that much ahead of the stream
time (sample ``m`` of the sources is at stream time ``m / fs + lookahead_s``), so the
published sample ``i`` of a stream is the acceleration at ``stamp + i / rate``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
from scipy import signal

from bearing_common.units import rpm_to_rad_s

from . import kernels
from .errors import RigConfigError
from .gearbox import SHAFT_AXIAL_SHARE, Gearbox, drivetrain_table, number_of_phases
from .housing import HousingModes
from .resample import DaqDecimator, numtaps_for
from .sensors import SENSOR_MODELS, Accelerometer, SensorModel, sensor_model


def axis_label(axis: Sequence[float]) -> str:
    """The AccelerometerBlock ``channel_axes`` text of a unit axis: '+x'/'-y'... or 'ux,uy,uz'."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    for i, name in enumerate('xyz'):
        if abs(abs(a[i]) - 1.0) < 1e-9:
            return ('+' if a[i] > 0 else '-') + name
    return ','.join(f'{v:.6g}' for v in a)


@dataclass(frozen=True)
class StreamSpec:
    """One accelerometer stream: which sensor, its axes and its sample rate.

    All channels of a stream share one sensor model and one rate (one DAQ group); each
    channel may sit at its own position (``positions``: a :class:`StructuralPath` name per
    channel; empty = every channel on the rig's first path).
    """

    sensor_id: str
    rate_hz: float
    sensor_model: Union[str, SensorModel]
    channel_names: Tuple[str, ...]
    axes: Tuple[Tuple[float, float, float], ...]   # unit measuring axes in the housing frame
    frame_id: str
    sensitivity_error: float = 0.0
    positions: Tuple[str, ...] = ()
    axis_labels: Tuple[str, ...] = ()              # published channel_axes; empty = from axes

    @property
    def channel_axes(self) -> List[str]:
        """The published ``channel_axes`` (a new list; the labels are made once per stream)."""
        return list(self._axis_texts)

    @cached_property
    def _axis_texts(self) -> Tuple[str, ...]:
        return self.axis_labels or tuple(axis_label(a) for a in self.axes)

    @property
    def model(self) -> SensorModel:
        """The sensor model (a :data:`~bearing_sim.rig.sensors.SENSOR_MODELS` entry or inline)."""
        return (self.sensor_model if isinstance(self.sensor_model, SensorModel)
                else sensor_model(self.sensor_model))


def default_streams(triaxial_rate_hz: float = 25600.0, uniaxial_rate_hz: float = 51200.0,
                    uniaxial_angles_rad: Sequence[float] = (math.pi / 2, 0.0),
                    ) -> Tuple[StreamSpec, StreamSpec]:
    """The seed's sensors: a PCB 356A17 triaxial (x, y, z) and two IMI 608A11 uniaxials mounted
    radially at ``uniaxial_angles_rad`` from +x towards +y (default: vertical, horizontal)."""
    uni_axes = tuple((math.cos(a), math.sin(a), 0.0) for a in uniaxial_angles_rad)
    uni_axes = tuple(tuple(0.0 if abs(v) < 1e-12 else v for v in ax) for ax in uni_axes)
    return (StreamSpec('triaxial', triaxial_rate_hz, 'PCB_356A17', ('x', 'y', 'z'),
                       ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)), 'housing_triaxial'),
            StreamSpec('uniaxial', uniaxial_rate_hz, 'IMI_608A11',
                       tuple(f'uniaxial_{chr(ord("a") + i)}' for i in range(len(uni_axes))),
                       uni_axes, 'housing'))


@dataclass(frozen=True)
class StructuralPath:
    """What an accelerometer at one position sees of the rig (SI units).

    The housing input at the position is ``bearing_gain`` x the bearing's outer-ring
    acceleration + ``drivetrain_gain`` x the drivetrain lines + structure-borne noise,
    filtered by the position's modes (:class:`~bearing_sim.rig.housing.HousingModes`).

    Parameters
    ----------
    name : str
        Position name (the streams' ``positions`` refer to it).
    modes_hz, damping, participation : tuple of float
        Structural modes between the bearing and the sensor: natural frequency [Hz], damping
        ratio, effective-mass share (each in [0, 1], sum <= 1).
    bearing_gain : float
        Share of the simulated bearing's outer-ring acceleration reaching the position.
    drivetrain_gain : float
        Share of the drivetrain lines reaching the position.
    structural_noise_m_s2 : float
        Broadband structure-borne noise at the reference speed [m/s^2 rms], scaled with
        ``(w / w_ref)**2``.
    lines : tuple of (float, float, float)
        Tonal lines that every channel at the position picks up after its sensor (electrical:
        mains, drive; they follow neither the shaft speed nor the modes): frequency [Hz],
        amplitude [m/s^2 rms], and the stream rate [Hz] they appear in (0: any stream; a line
        of one acquisition system only names that system's rate).
    orders : tuple of (float, float, float)
        Lines locked to the shaft angle that reach the position through its modes (unbalance,
        misalignment, motor orders): order (frequency / monitored shaft speed), amplitude
        [m/s^2 rms along any radial axis: a rotating excitation, as the drivetrain's shaft
        lines] at the reference speed, and the exponent ``e`` of its speed scaling
        ``(w / w_ref)**e`` (docs/rig_file.md, ``orders``).
    structural_noise_highpass_hz : float
        Corner [Hz] of a second-order (Butterworth) high-pass the structure-borne noise passes
        (its PSD falls as ``f^4`` below it: a machine's broadband excitation has little
        acceleration at low frequency); 0: white. ``structural_noise_m_s2`` is the rms before it.
    noise_modes : tuple of (float, float, float), optional
        The structure-borne noise's own path to the position: modes (frequency [Hz], damping
        ratio, participation), as ``modes_hz``/``damping``/``participation``. A machine's
        broadband noise enters the structure elsewhere (motor, coupling, base) and reaches the
        sensor by another way than the bearing's vibration does. Given, the noise passes these
        modes and the bearing, the drivetrain and the order lines pass the position's modes;
        None (the default): the noise passes the position's modes with the rest.
    """

    name: str = 'housing'
    modes_hz: Tuple[float, ...] = (5600.0, 9300.0)
    damping: Tuple[float, ...] = (0.03, 0.02)
    participation: Tuple[float, ...] = (0.25, 0.1)
    bearing_gain: float = 1.0
    drivetrain_gain: float = 1.0
    structural_noise_m_s2: float = 0.3
    lines: Tuple[Tuple[float, float, float], ...] = ()
    orders: Tuple[Tuple[float, float, float], ...] = ()
    structural_noise_highpass_hz: float = 0.0
    noise_modes: Optional[Tuple[Tuple[float, float, float], ...]] = None

    def noise_mode_columns(self) -> Tuple[Tuple[float, ...], Tuple[float, ...], Tuple[float, ...]]:
        """``noise_modes`` as (frequencies [Hz], damping ratios, participations), the form of
        ``modes_hz``/``damping``/``participation``; empty when there are none."""
        m = self.noise_modes or ()
        return (tuple(float(v[0]) for v in m), tuple(float(v[1]) for v in m),
                tuple(float(v[2]) for v in m))

    def check(self, fs: float) -> None:
        """Raises :class:`RigConfigError` with field ``paths.<name>.<field>``."""
        f = f'paths.{self.name}.'
        modes = list(self.modes_hz)
        if not all(0 < m < 0.5 * fs for m in modes):
            raise RigConfigError(f + 'modes_hz',
                                 f'{modes}: each mode must lie between 0 and model_rate_hz/2 = '
                                 f'{0.5 * fs} Hz')
        for name in ('damping', 'participation'):
            if len(getattr(self, name)) != len(modes):
                raise RigConfigError(f + name,
                                     f'{list(getattr(self, name))}: give one value per mode '
                                     f'({len(modes)} modes: {modes})')
        if not all(0 < z < 1 for z in self.damping):
            raise RigConfigError(f + 'damping', f'{list(self.damping)}: each ratio in (0, 1)')
        part = list(self.participation)
        if not (all(0 <= p <= 1 for p in part) and sum(part) <= 1):
            raise RigConfigError(f + 'participation', f'{part}: each in [0, 1], sum <= 1')
        if self.noise_modes is not None:
            for i, m in enumerate(self.noise_modes):
                if len(m) != 3:
                    raise RigConfigError(f'{f}noise_modes[{i}]',
                                         f'{m}: give (frequency_hz, damping_ratio, participation)')
                hz, z, q = (float(v) for v in m)
                if not (math.isfinite(hz) and 0 < hz < 0.5 * fs):
                    raise RigConfigError(f'{f}noise_modes[{i}].frequency_hz',
                                         f'{hz}: must lie between 0 and model_rate_hz/2 = '
                                         f'{0.5 * fs} Hz')
                if not 0 < z < 1:
                    raise RigConfigError(f'{f}noise_modes[{i}].damping_ratio', f'{z}: in (0, 1)')
                if not 0 <= q <= 1:
                    raise RigConfigError(f'{f}noise_modes[{i}].participation', f'{q}: in [0, 1]')
            if sum(float(m[2]) for m in self.noise_modes) > 1:
                raise RigConfigError(f + 'noise_modes',
                                     f'participations {[m[2] for m in self.noise_modes]}: sum '
                                     '<= 1 (shares of the effective mass)')
        for name in ('bearing_gain', 'drivetrain_gain', 'structural_noise_m_s2'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise RigConfigError(f + name, f'{v}: must be a finite number >= 0')
        for i, line in enumerate(self.lines):
            if len(line) != 3:
                raise RigConfigError(
                    f'{f}lines[{i}]',
                    f'{line}: give (frequency_hz, amplitude_m_s2, stream_rate_hz)')
            hz, amp, rate = (float(x) for x in line)
            if not (math.isfinite(hz) and 0 < hz < 0.5 * fs):
                raise RigConfigError(f'{f}lines[{i}].frequency_hz',
                                     f'{hz}: must lie between 0 and '
                                     f'model_rate_hz/2 = {0.5 * fs} Hz')
            if not (math.isfinite(amp) and amp >= 0):
                raise RigConfigError(f'{f}lines[{i}].amplitude_m_s2',
                                     f'{amp}: must be a finite rms >= 0 m/s^2')
            if not (math.isfinite(rate) and rate >= 0):
                raise RigConfigError(f'{f}lines[{i}].stream_rate_hz',
                                     f'{rate}: a stream rate in Hz, or 0 for any')
        hp = self.structural_noise_highpass_hz
        if not (math.isfinite(hp) and 0 <= hp < 0.5 * fs):
            raise RigConfigError(f + 'structural_noise_highpass_hz',
                                 f'{hp}: 0 (white) or a corner below model_rate_hz/2 = '
                                 f'{0.5 * fs} Hz')
        for i, line in enumerate(self.orders):
            if len(line) != 3:
                raise RigConfigError(
                    f'{f}orders[{i}]', f'{line}: give (order, amplitude_m_s2, speed_exponent)')
            order, amp, e = (float(x) for x in line)
            if not (math.isfinite(order) and order > 0):
                raise RigConfigError(f'{f}orders[{i}].order',
                                     f'{order}: a multiple of the shaft speed > 0')
            if not (math.isfinite(amp) and amp >= 0):
                raise RigConfigError(f'{f}orders[{i}].amplitude_m_s2',
                                     f'{amp}: must be a finite rms >= 0 m/s^2')
            if not (math.isfinite(e) and 0 <= e <= 6):
                raise RigConfigError(f'{f}orders[{i}].speed_exponent', f'{e}: must be in 0..6')


@dataclass
class RigConfig:
    """Everything the housing sees besides the bearing, and the sensors (SI units)."""

    model_rate_hz: float = 51200.0
    block_duration_s: float = 0.1
    streams: Tuple[StreamSpec, ...] = field(default_factory=default_streams)
    gearbox: Gearbox = field(default_factory=Gearbox)
    shaft_1x_m_s2: Tuple[float, ...] = (0.2, 0.3, 0.15)
    shaft_harmonics: int = 3
    mesh_m_s2: Tuple[float, ...] = (2.0, 1.2)
    mesh_harmonics: int = 3
    mesh_modulation: float = 0.2
    reference_speed_rad_s: float = rpm_to_rad_s(600.0)
    paths: Tuple[StructuralPath, ...] = (StructuralPath(),)
    sensor_noise: bool = True
    seed: int = 0

    def check(self) -> None:
        """Validate every field (and how they fit together).

        Raises
        ------
        RigConfigError
            Naming the field (``'<sensor_id>.rate_hz'`` for a stream, ``'paths.<name>.modes_hz'``
            for a structural path) and what is allowed.
        """
        fs = float(self.model_rate_hz)
        if not fs > 0:
            raise RigConfigError('model_rate_hz', f'{fs} Hz: must be > 0')
        n = self.block_duration_s * fs
        if abs(n - round(n)) > 1e-6 or round(n) < 1:
            raise RigConfigError('block_duration_s',
                                 f'{self.block_duration_s} s x model rate {fs} Hz = {n} samples; '
                                 'choose a block duration that is a whole number of samples')
        if not self.paths:
            raise RigConfigError('paths', 'give at least one structural path (sensor position)')
        names = [pa.name for pa in self.paths]
        if len(set(names)) != len(names):
            raise RigConfigError('paths', f'{names}: position names must be unique')
        for pa in self.paths:
            pa.check(fs)
        ids = [s.sensor_id for s in self.streams]
        if len(set(ids)) != len(ids):
            raise RigConfigError('streams',
                                 f'{ids}: stream (sensor) ids must be unique (one topic each)')
        for s in self.streams:
            f = fs / s.rate_hz if s.rate_hz > 0 else math.inf
            if abs(f - round(f)) > 1e-9 or round(f) < 1:
                raise RigConfigError(f'{s.sensor_id}.rate_hz',
                                     f'{s.rate_hz} Hz must divide the model rate {fs} Hz '
                                     '(integer decimation); e.g. 25600 or 51200 Hz with a '
                                     '51200 Hz model')
            if int(round(n)) % int(round(f)):
                raise RigConfigError('block_duration_s',
                                     f'a block of {int(round(n))} model samples does not '
                                     f'split into whole samples at {s.rate_hz} Hz ({s.sensor_id})')
            if not s.axes:
                raise RigConfigError(f'{s.sensor_id}.axes', 'give at least one measuring axis')
            if not isinstance(s.sensor_model, SensorModel) and s.sensor_model not in SENSOR_MODELS:
                raise RigConfigError(f'{s.sensor_id}.sensor_model',
                                     f'{s.sensor_model!r} is not one of '
                                     f'{", ".join(sorted(SENSOR_MODELS))}')
            if len(s.channel_names) != len(s.axes) or len(set(s.channel_names)) != len(s.axes):
                raise RigConfigError(f'{s.sensor_id}.channel_names',
                                     f'{list(s.channel_names)}: give one '
                                     f'unique name per measuring axis ({len(s.axes)} axes)')
            for name, seq in (('positions', s.positions), ('axis_labels', s.axis_labels)):
                if seq and len(seq) != len(s.axes):
                    raise RigConfigError(f'{s.sensor_id}.{name}',
                                         f'{list(seq)}: give one per channel '
                                         f'({len(s.axes)} channels) or none')
            bad = [p for p in s.positions if p not in names]
            if bad:
                raise RigConfigError(f'{s.sensor_id}.positions',
                                     f'{bad} not among the structural paths {names}')
        n_shafts, n_stages = len(self.gearbox.stages) + 1, len(self.gearbox.stages)
        if len(self.shaft_1x_m_s2) != n_shafts or min(self.shaft_1x_m_s2) < 0:
            raise RigConfigError('shaft_1x_m_s2',
                                 f'{list(self.shaft_1x_m_s2)}: give {n_shafts} amplitudes >= 0 '
                                 f'(one per shaft: {", ".join(self.gearbox.shaft_names)})')
        if len(self.mesh_m_s2) != n_stages or (n_stages and min(self.mesh_m_s2) < 0):
            raise RigConfigError('mesh_m_s2',
                                 f'{list(self.mesh_m_s2)}: give {n_stages} amplitudes >= 0 (one '
                                 'per gear stage)')
        if not self.reference_speed_rad_s > 0:
            raise RigConfigError('reference_speed_rad_s',
                                 f'{self.reference_speed_rad_s}: must be > 0')

    def channel_paths(self, s: StreamSpec) -> List[int]:
        """Index into :attr:`paths` of each channel of stream ``s``."""
        names = [pa.name for pa in self.paths]
        return [names.index(p) for p in s.positions] if s.positions else [0] * len(s.axes)


def _speed_samples(shaft_speed_rad_s, n: int) -> np.ndarray:
    """The shaft speed at each of a block's ``n`` samples as a contiguous float array [rad/s].

    Raises
    ------
    ValueError
        When it is not one speed per sample.
    """
    w = np.ascontiguousarray(shaft_speed_rad_s, dtype=float)
    if w.shape != (n,):
        raise ValueError(f'shaft speed has shape {w.shape}; expected ({n},), one per bearing '
                         'sample')
    return w


class RigChain:
    """Streaming signal chain of :class:`RigConfig` (state carried from block to block).

    Attributes
    ----------
    n_model : int
        Samples per block at the internal rate.
    n_stream : dict
        Samples per block of each stream.
    lookahead_s : float
        How far ahead of the stream time the sources must run [s] (the DAQ filter delay).
    """

    def __init__(self, cfg: RigConfig):
        """Raises :class:`~bearing_sim.rig.errors.RigConfigError` naming the invalid field."""
        cfg.check()
        self.cfg = cfg
        fs = float(cfg.model_rate_hz)
        self.n_model = int(round(cfg.block_duration_s * fs))
        self.factors = {s.sensor_id: int(round(fs / s.rate_hz)) for s in cfg.streams}
        numtaps = max(numtaps_for(f) for f in self.factors.values())
        self.decimators = {s.sensor_id: DaqDecimator(self.factors[s.sensor_id], numtaps,
                                                     len(s.axes))
                           for s in cfg.streams}
        self.delay_samples = next(iter(self.decimators.values())).delay_samples
        self.lookahead_s = self.delay_samples / fs
        self.n_stream = {k: self.n_model // f for k, f in self.factors.items()}
        self.housings = [HousingModes(pa.modes_hz, pa.damping, pa.participation, fs, 3)
                         for pa in cfg.paths]
        # the structure-borne noise's own path where a position has one (noise_modes), else None
        self._noise_paths = [None if pa.noise_modes is None
                             else HousingModes(*pa.noise_mode_columns(), fs, 3)
                             for pa in cfg.paths]
        seeds = np.random.SeedSequence(cfg.seed).spawn(3 + len(cfg.streams))
        self.sensors = {s.sensor_id: Accelerometer(s.model, s.axes, fs, s.sensitivity_error,
                                                   cfg.sensor_noise, seeds[2 + i])
                        for i, s in enumerate(cfg.streams)}
        # Channels of each stream grouped into runs at one position: (path index, first, end).
        self._runs = {}
        for s in cfg.streams:
            idx, runs = cfg.channel_paths(s), []
            for c, p in enumerate(idx):
                if runs and runs[-1][0] == p:
                    runs[-1][2] = c + 1
                else:
                    runs.append([p, c, c + 1])
            self._runs[s.sensor_id] = [tuple(r) for r in runs]
        self._rng = np.random.default_rng(seeds[0])
        self._phases = np.random.default_rng(seeds[1]).uniform(
            0, 2 * np.pi, number_of_phases(cfg.shaft_harmonics, cfg.mesh_harmonics, cfg.gearbox))
        self._lines = drivetrain_table(cfg.gearbox, cfg.shaft_1x_m_s2, cfg.shaft_harmonics,
                                       cfg.mesh_m_s2, cfg.mesh_harmonics, self._phases)
        self.theta_rad = 0.0          # monitored shaft angle at the last processed sample
        self.dt = 1.0 / fs
        # tonal lines of each stream: (first channel, end channel, frequency [Hz], peak [m/s^2],
        # phase [rad]), phases from their own seed (a rig without lines draws nothing)
        rng_lines = np.random.default_rng(seeds[2 + len(cfg.streams)])
        self._tones = {}
        for s in cfg.streams:
            tones = []
            for p, a, e in self._runs[s.sensor_id]:
                for hz, amp, rate in cfg.paths[p].lines:
                    if amp > 0 and (rate == 0 or abs(rate - s.rate_hz) < 1e-6 * s.rate_hz):
                        tones.append(
                            (a, e, hz, math.sqrt(2.0) * amp, rng_lines.uniform(0, 2 * np.pi)))
            self._tones[s.sensor_id] = tones
        self._n_done = 0              # internal samples processed (time of the tonal lines)
        # each path's shaft-order lines (orders, peak phasors, speed exponents), phases from
        # their own seed (a rig without order lines draws nothing)
        rng_orders = np.random.default_rng(np.random.SeedSequence(cfg.seed).spawn(
            4 + len(cfg.streams))[3 + len(cfg.streams)])
        # each path's structure-borne noise high-pass: (sos, state (sections, 2, 3)) or None
        self._noise_highpass = []
        for pa in cfg.paths:
            hp = pa.structural_noise_highpass_hz
            sos = signal.butter(2, hp, 'highpass', fs=fs, output='sos') if hp > 0 else None
            self._noise_highpass.append(
                None if sos is None else (sos, np.zeros((sos.shape[0], 2, 3))))
        self._orders = []
        for pa in cfg.paths:
            o = np.array([v[0] for v in pa.orders], dtype=float)
            ph = rng_orders.uniform(0, 2 * np.pi, o.size)
            c = np.array([math.sqrt(2.0) * v[1] for v in pa.orders]) * np.exp(1j * ph)
            self._orders.append((o, c.astype(complex),
                                 np.array([v[2] for v in pa.orders], dtype=float)))

    def housing_input(self, bearing_xy: np.ndarray, shaft_speed_rad_s: np.ndarray,
                      path: int = 0, angles=None) -> np.ndarray:
        """Acceleration at the mounting of structural path ``path`` [m/s^2], ``(n, 3)``: bearing +
        drivetrain + noise (a path with ``noise_modes``: without its noise, which takes its own
        way). Advances the shaft angle: call it once per block for each path, in order.
        ``angles``: the block's :func:`.kernels.shaft_angles` of ``shaft_speed_rad_s`` when the
        caller has them (the same for every path), else computed here."""
        return self._inputs(bearing_xy, shaft_speed_rad_s, path, angles)[0]

    def _inputs(self, bearing_xy, shaft_speed_rad_s, path, angles):
        """(:meth:`housing_input`, the path's structure-borne noise at the block's speed
        ``(n, 3)`` where it takes its own way (``noise_modes``), else None)."""
        c, pa = self.cfg, self.cfg.paths[path]
        b = np.ascontiguousarray(bearing_xy, dtype=float)
        w = _speed_samples(shaft_speed_rad_s, b.shape[0])
        phi, q = (kernels.shaft_angles(self.dt, w, c.reference_speed_rad_s) if angles is None
                  else angles)
        if pa.bearing_gain != 1.0:
            b = b * pa.bearing_gain
        lines = self._lines
        if pa.drivetrain_gain != 1.0:
            lines = (lines[0], lines[1] * pa.drivetrain_gain) + tuple(lines[2:])
        noise = (self._rng.normal(0.0, pa.structural_noise_m_s2, (w.size, 3))
                 if pa.structural_noise_m_s2 > 0
                 else np.zeros((0, 0)))
        hp = self._noise_highpass[path]
        if hp is not None and noise.size:
            noise, hp[1][:] = signal.sosfilt(hp[0], noise, axis=0, zi=hp[1])
        x = np.empty((w.size, 3))
        apart = None
        if self._noise_paths[path] is not None:
            # the noise takes its own path (noise_modes): kept apart, at the block's speed
            apart = noise * (q * q)[:, None] if noise.size else None
            noise = np.zeros((0, 0))
        theta = kernels.housing_input(self.theta_rad, phi, q, b, noise, *lines,
                                      c.mesh_modulation, SHAFT_AXIAL_SHARE, x)
        orders, coef, expo = self._orders[path]
        if orders.size:                # the path's own lines: drivetrain_gain does not apply
            kernels.order_lines(self.theta_rad, phi, q, orders, coef, expo, SHAFT_AXIAL_SHARE,
                                x)
        if path == len(c.paths) - 1:
            self.theta_rad = theta
        return x, apart

    def position_acceleration(self, bearing_xy: np.ndarray, shaft_speed_rad_s: np.ndarray,
                              path: int = 0, angles=None) -> np.ndarray:
        """Acceleration at the sensors of structural path ``path`` [m/s^2], ``(n, 3)``: the
        :meth:`housing_input` through the path's modes, plus, where the path has
        ``noise_modes``, its structure-borne noise through those. Call it as
        :meth:`housing_input` (once per block for each path, in order)."""
        x, apart = self._inputs(bearing_xy, shaft_speed_rad_s, path, angles)
        y = self.housings[path].process(x)
        if apart is not None:
            y += self._noise_paths[path].process(apart)
        return y

    def process(self, bearing_xy: np.ndarray,
                shaft_speed_rad_s: np.ndarray) -> Dict[str, np.ndarray]:
        """One block: bearing acceleration ``(n_model, 2)`` [m/s^2] and the shaft speed at each
        internal sample [rad/s] -> ``{sensor_id: (n_channels, n_stream) float32}`` [m/s^2]."""
        b = np.asarray(bearing_xy, dtype=float)
        if b.shape != (self.n_model, 2):
            raise ValueError(f'bearing block has shape {b.shape}; expected ({self.n_model}, 2)')
        if not np.all(np.isfinite(b)):
            raise ValueError('bearing block contains NaN or inf; the model diverged')
        w = _speed_samples(shaft_speed_rad_s, self.n_model)
        angles = kernels.shaft_angles(self.dt, w, self.cfg.reference_speed_rad_s)
        housed = [self.position_acceleration(b, w, i, angles) for i in range(len(self.housings))]
        out = {}
        for s in self.cfg.streams:
            dec = self.decimators[s.sensor_id]
            buf = dec.input_buffer(self.n_model)
            sensor, runs = self.sensors[s.sensor_id], self._runs[s.sensor_id]
            if len(runs) == 1:
                sensor.measure(housed[runs[0][0]], buf)
            else:
                sensor.measure_channels([(housed[p], a, e) for p, a, e in runs], buf)
            if self._tones[s.sensor_id]:
                t = (self._n_done + np.arange(self.n_model)) * self.dt
                for a, e, hz, peak, phase in self._tones[s.sensor_id]:
                    buf[a:e] += peak * np.sin(2.0 * np.pi * hz * t + phase)
            out[s.sensor_id] = dec.process_channels(buf).astype(np.float32)
        self._n_done += self.n_model
        return out
