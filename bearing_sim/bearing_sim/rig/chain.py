"""The rig's signal chain: from the bearing's outer-ring acceleration to the published streams.

Per block, at the rig's internal rate (the bearing model's output rate, 51.2 kHz by default)::

    bearing outer ring (x, y)  ----+
    shaft harmonics, gear meshes --+--> housing modes (x, y, z) --> accelerometer --> DAQ filter
    broadband structural noise ----+    (transmissibility)         (per sensor)       + decimation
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
from typing import Dict, List, Sequence, Tuple

import numpy as np

from . import kernels
from .errors import RigConfigError
from .gearbox import SHAFT_AXIAL_SHARE, Gearbox, drivetrain_table, number_of_phases
from .housing import HousingModes
from .resample import DaqDecimator, numtaps_for
from .sensors import SENSOR_MODELS, Accelerometer, sensor_model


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
    """One accelerometer stream: which sensor, its axes and its sample rate."""

    sensor_id: str
    rate_hz: float
    sensor_model: str
    channel_names: Tuple[str, ...]
    axes: Tuple[Tuple[float, float, float], ...]   # unit measuring axes in the housing frame
    frame_id: str
    sensitivity_error: float = 0.0

    @property
    def channel_axes(self) -> List[str]:
        return [axis_label(a) for a in self.axes]


def default_streams(triaxial_rate_hz: float = 25600.0, uniaxial_rate_hz: float = 51200.0,
                    uniaxial_angles_rad: Sequence[float] = (math.pi / 2, 0.0)) -> Tuple[StreamSpec, StreamSpec]:
    """The seed's sensors: a PCB 356A17 triaxial (x, y, z) and two IMI 608A11 uniaxials mounted
    radially at ``uniaxial_angles_rad`` from +x towards +y (default: vertical, horizontal)."""
    uni_axes = tuple((math.cos(a), math.sin(a), 0.0) for a in uniaxial_angles_rad)
    uni_axes = tuple(tuple(0.0 if abs(v) < 1e-12 else v for v in ax) for ax in uni_axes)
    return (StreamSpec('triaxial', triaxial_rate_hz, 'PCB_356A17', ('x', 'y', 'z'),
                       ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)), 'housing_triaxial'),
            StreamSpec('uniaxial', uniaxial_rate_hz, 'IMI_608A11',
                       tuple(f'uniaxial_{chr(ord("a") + i)}' for i in range(len(uni_axes))),
                       uni_axes, 'housing'))


@dataclass
class RigConfig:
    """Everything the housing sees besides the bearing, and the sensors (SI units)."""

    model_rate_hz: float = 51200.0
    block_duration_s: float = 0.1
    streams: Tuple[StreamSpec, ...] = field(default_factory=default_streams)
    gearbox: Gearbox = field(default_factory=Gearbox)
    shaft_1x_m_s2: Tuple[float, float, float] = (0.2, 0.3, 0.15)
    shaft_harmonics: int = 3
    mesh_m_s2: Tuple[float, float] = (2.0, 1.2)
    mesh_harmonics: int = 3
    mesh_modulation: float = 0.2
    reference_speed_rad_s: float = 600.0 * 2 * math.pi / 60.0
    housing_modes_hz: Tuple[float, ...] = (5600.0, 9300.0)
    housing_damping: Tuple[float, ...] = (0.03, 0.02)
    housing_participation: Tuple[float, ...] = (0.25, 0.1)
    structural_noise_m_s2: float = 0.3
    sensor_noise: bool = True
    seed: int = 0

    def check(self) -> None:
        """Validate every field (and how they fit together).

        Raises
        ------
        RigConfigError
            Naming the field (``'<sensor_id>.rate_hz'`` etc. for a stream) and what is allowed.
        """
        fs = float(self.model_rate_hz)
        if not fs > 0:
            raise RigConfigError('model_rate_hz', f'{fs} Hz: must be > 0')
        n = self.block_duration_s * fs
        if abs(n - round(n)) > 1e-6 or round(n) < 1:
            raise RigConfigError('block_duration_s', f'{self.block_duration_s} s x model rate {fs} Hz = {n} '
                                 'samples; choose a block duration that is a whole number of samples')
        for s in self.streams:
            f = fs / s.rate_hz if s.rate_hz > 0 else math.inf
            if abs(f - round(f)) > 1e-9 or round(f) < 1:
                raise RigConfigError(f'{s.sensor_id}.rate_hz', f'{s.rate_hz} Hz must divide the model rate '
                                     f'{fs} Hz (integer decimation); e.g. 25600 or 51200 Hz with a 51200 Hz model')
            if int(round(n)) % int(round(f)):
                raise RigConfigError('block_duration_s', f'a block of {int(round(n))} model samples does not '
                                     f'split into whole samples at {s.rate_hz} Hz ({s.sensor_id})')
            if not s.axes:
                raise RigConfigError(f'{s.sensor_id}.axes', 'give at least one measuring axis')
            if s.sensor_model not in SENSOR_MODELS:
                raise RigConfigError(f'{s.sensor_id}.sensor_model', f'{s.sensor_model!r} is not one of '
                                     f'{", ".join(sorted(SENSOR_MODELS))}')
        if len(self.shaft_1x_m_s2) != 3 or min(self.shaft_1x_m_s2) < 0:
            raise RigConfigError('shaft_1x_m_s2', f'{list(self.shaft_1x_m_s2)}: give 3 amplitudes >= 0 '
                                 '(input, intermediate, output shaft)')
        if len(self.mesh_m_s2) != 2 or min(self.mesh_m_s2) < 0:
            raise RigConfigError('mesh_m_s2', f'{list(self.mesh_m_s2)}: give 2 amplitudes >= 0 (stage 1, 2)')
        if not self.reference_speed_rad_s > 0:
            raise RigConfigError('reference_speed_rad_s', f'{self.reference_speed_rad_s}: must be > 0')
        modes = list(self.housing_modes_hz)
        if not all(0 < f < 0.5 * fs for f in modes):
            raise RigConfigError('housing_modes_hz', f'{modes}: each mode must lie between 0 and model_rate_hz/2 '
                                 f'= {0.5 * fs} Hz')
        for name in ('housing_damping', 'housing_participation'):
            if len(getattr(self, name)) != len(modes):
                raise RigConfigError(name, f'{list(getattr(self, name))}: give one value per housing mode '
                                     f'({len(modes)} modes: {modes})')
        if not all(0 < z < 1 for z in self.housing_damping):
            raise RigConfigError('housing_damping', f'{list(self.housing_damping)}: each ratio in (0, 1)')
        part = list(self.housing_participation)
        if not (all(0 <= p <= 1 for p in part) and sum(part) <= 1):
            raise RigConfigError('housing_participation', f'{part}: each in [0, 1], sum <= 1')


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
        self.decimators = {s.sensor_id: DaqDecimator(self.factors[s.sensor_id], numtaps, len(s.axes))
                           for s in cfg.streams}
        self.delay_samples = next(iter(self.decimators.values())).delay_samples
        self.lookahead_s = self.delay_samples / fs
        self.n_stream = {k: self.n_model // f for k, f in self.factors.items()}
        self.housing = HousingModes(cfg.housing_modes_hz, cfg.housing_damping, cfg.housing_participation, fs, 3)
        seeds = np.random.SeedSequence(cfg.seed).spawn(2 + len(cfg.streams))
        self.sensors = {s.sensor_id: Accelerometer(sensor_model(s.sensor_model), s.axes, fs,
                                                   s.sensitivity_error, cfg.sensor_noise, seeds[2 + i])
                        for i, s in enumerate(cfg.streams)}
        self._rng = np.random.default_rng(seeds[0])
        self._phases = np.random.default_rng(seeds[1]).uniform(
            0, 2 * np.pi, number_of_phases(cfg.shaft_harmonics, cfg.mesh_harmonics))
        self._lines = drivetrain_table(cfg.gearbox, cfg.shaft_1x_m_s2, cfg.shaft_harmonics, cfg.mesh_m_s2,
                                       cfg.mesh_harmonics, self._phases)
        self.theta_rad = 0.0          # intermediate shaft angle at the last processed sample
        self.dt = 1.0 / fs

    def housing_input(self, bearing_xy: np.ndarray, shaft_speed_rad_s: np.ndarray) -> np.ndarray:
        """Acceleration at the housing mounting [m/s^2], ``(n, 3)``: bearing + drivetrain + noise."""
        c = self.cfg
        w = np.ascontiguousarray(shaft_speed_rad_s, dtype=float)
        b = np.ascontiguousarray(bearing_xy, dtype=float)
        if w.shape != (b.shape[0],):
            raise ValueError(f'shaft speed has shape {w.shape}; expected ({b.shape[0]},), one per bearing sample')
        noise = (self._rng.normal(0.0, c.structural_noise_m_s2, (w.size, 3)) if c.structural_noise_m_s2 > 0
                 else np.zeros((0, 0)))
        x = np.empty((w.size, 3))
        self.theta_rad = kernels.housing_input(self.theta_rad, self.dt, w, c.reference_speed_rad_s, b, noise,
                                               *self._lines, c.mesh_modulation, SHAFT_AXIAL_SHARE, x)
        return x

    def process(self, bearing_xy: np.ndarray, shaft_speed_rad_s: np.ndarray) -> Dict[str, np.ndarray]:
        """One block: bearing acceleration ``(n_model, 2)`` [m/s^2] and the shaft speed at each
        internal sample [rad/s] -> ``{sensor_id: (n_channels, n_stream) float32}`` [m/s^2]."""
        b = np.asarray(bearing_xy, dtype=float)
        if b.shape != (self.n_model, 2):
            raise ValueError(f'bearing block has shape {b.shape}; expected ({self.n_model}, 2)')
        if not np.all(np.isfinite(b)):
            raise ValueError('bearing block contains NaN or inf; the model diverged')
        housed = self.housing.process(self.housing_input(b, shaft_speed_rad_s))
        out = {}
        for s in self.cfg.streams:
            dec = self.decimators[s.sensor_id]
            buf = dec.input_buffer(self.n_model)
            self.sensors[s.sensor_id].measure(housed, buf)
            out[s.sensor_id] = dec.process_channels(buf).astype(np.float32)
        return out
