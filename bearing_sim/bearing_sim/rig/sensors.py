"""Accelerometer models: what an ICP/IEPE accelerometer does to the acceleration it sits on.

Signal chain of one sensing axis (all streaming, state carried between blocks):

1. transverse (cross-axis) sensitivity: the axis also sees ``cross_axis`` of the
   acceleration perpendicular to it;
2. the sensor's mechanical resonance: a lightly damped second-order low-pass
   ``w_n^2 / (s^2 + 2 zeta w_n s + w_n^2)`` (flat below, up to ``1 / (2 zeta)`` at ``f_n``);
3. the ICP coupling high-pass (first order, corner ``highpass_hz``);
4. sensitivity error: the DAQ converts volts with the nominal sensitivity, so a sensor
   whose real sensitivity is off by ``e`` reads ``(1 + e)`` times the acceleration;
5. electrical noise: white, with the datasheet's broadband resolution as rms over its
   band (1 Hz - 10 kHz), i.e. a density ``resolution / sqrt(band)``;
6. clipping at the measurement range (the amplifier saturates).

Datasheet values (PCB Piezotronics, nominal; the corner and resonance frequencies are
derived from the published frequency-range tolerance, see the notes of each entry).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

from bearing_common.units import STANDARD_GRAVITY_M_S2 as G0  # to read datasheets given in g

from .kernels import accelerometer


@dataclass(frozen=True)
class SensorModel:
    """Nominal properties of an accelerometer model (SI units)."""

    name: str
    sensitivity_v_per_m_s2: float   # nominal sensitivity [V/(m/s^2)]
    range_m_s2: float               # measurement range, +- [m/s^2 peak]
    resonance_hz: float             # mounted resonance [Hz]
    resonance_damping: float        # damping ratio of that resonance
    highpass_hz: float              # first-order corner of the ICP coupling [Hz]
    noise_rms_m_s2: float           # broadband resolution [m/s^2 rms] over noise_band_hz
    noise_band_hz: tuple            # band of the resolution spec [Hz]
    cross_axis: float               # transverse sensitivity (fraction)
    notes: str = ''


SENSOR_MODELS = {
    # PCB 356A17: triaxial, 500 mV/g, +-10 g pk, frequency range (+-5 %) 0.5 Hz - 3 kHz,
    # broadband resolution 0.00005 g rms (1 Hz - 10 kHz), transverse sensitivity <= 5 %.
    # -5 % at 0.5 Hz puts a first-order corner at 0.5 / 3.04 = 0.164 Hz; +5 % at 3 kHz
    # for a lightly damped resonance (gain ~ 1 / (1 - r^2)) puts it at 3 kHz / sqrt(0.05/1.05)
    # = 13.7 kHz.
    'PCB_356A17': SensorModel('PCB_356A17', 0.500 / G0, 10.0 * G0, 13.7e3, 0.03, 0.164,
                              5e-5 * G0, (1.0, 10e3), 0.05,
                              'triaxial, 500 mV/g; corner and resonance derived from the '
                              '+-5 % range'),
    # IMI (PCB) 608A11: uniaxial industrial ICP, 100 mV/g, +-50 g pk, frequency range
    # (+-3 dB) 0.5 Hz - 10 kHz, mounted resonance ~23 kHz, broadband resolution 350 ug rms
    # (1 Hz - 10 kHz), transverse sensitivity <= 7 %. -3 dB at 0.5 Hz = first-order corner.
    'IMI_608A11': SensorModel('IMI_608A11', 0.100 / G0, 50.0 * G0, 23.0e3, 0.03, 0.5,
                              350e-6 * G0, (1.0, 10e3), 0.07,
                              'uniaxial industrial, 100 mV/g'),
}


def sensor_model(name: str) -> SensorModel:
    """The catalog entry ``name`` of :data:`SENSOR_MODELS` (ValueError listing the valid names)."""
    if name not in SENSOR_MODELS:
        raise ValueError(f'unknown accelerometer model {name!r}; valid models: '
                         f'{", ".join(sorted(SENSOR_MODELS))}')
    return SENSOR_MODELS[name]


def sensor_response(f_hz, model: SensorModel) -> np.ndarray:
    """Analog frequency response of the sensor (resonance and ICP high-pass), complex."""
    s = 2j * math.pi * np.asarray(f_hz, dtype=float)
    wn = 2 * math.pi * model.resonance_hz
    wc = 2 * math.pi * model.highpass_hz
    return wn ** 2 / (s ** 2 + 2 * model.resonance_damping * wn * s + wn ** 2) * s / (s + wc)


def sensor_sos(model: SensorModel, fs_hz: float) -> np.ndarray:
    """Digital resonance + high-pass of ``model`` at ``fs_hz`` as SOS (bilinear, pre-warped).

    A resonance at or above 0.49 ``fs_hz`` cannot be represented at that rate; it is then
    left out (its in-band effect, ``1 / (1 - (f / f_n)^2)``, is below +25 % up to 0.45 fs).
    """
    sections = []
    if model.resonance_hz < 0.49 * fs_hz:
        w = 2.0 * fs_hz * math.tan(math.pi * model.resonance_hz / fs_hz)
        b, a = signal.bilinear([w * w], [1.0, 2 * model.resonance_damping * w, w * w], fs=fs_hz)
        sections.append(signal.tf2sos(b, a))
    wc = 2.0 * fs_hz * math.tan(math.pi * model.highpass_hz / fs_hz)
    b, a = signal.bilinear([1.0, 0.0], [1.0, wc], fs=fs_hz)
    sections.append(signal.tf2sos(b, a))
    return np.vstack(sections)


def white_noise_rms(model: SensorModel, fs_hz: float) -> float:
    """Rms [m/s^2] of white noise at ``fs_hz`` whose rms in the datasheet band equals the
    resolution."""
    lo, hi = model.noise_band_hz
    band = min(hi, 0.5 * fs_hz) - lo
    return model.noise_rms_m_s2 * math.sqrt(0.5 * fs_hz / band)


class Accelerometer:
    """Streaming model of one (multi-axis) accelerometer.

    Parameters
    ----------
    model : SensorModel
        Catalog entry.
    axes : (n_ch, 3) array
        Unit measuring axis of each channel in the housing frame (x, y, z).
    fs_hz : float
        Rate of the input acceleration [Hz] (the rig's internal rate).
    sensitivity_error : float
        Real / nominal sensitivity - 1 (e.g. 0.03 = reads 3 % high).
    noise : bool
        Add the electrical noise.
    seed : int
        Seed of the noise generator (deterministic streams).
    """

    def __init__(self, model: SensorModel, axes, fs_hz: float, sensitivity_error: float = 0.0,
                 noise: bool = True, seed: int = 0):
        ax = np.asarray(axes, dtype=float)
        self.model = model
        self.axes = ax / np.linalg.norm(ax, axis=1, keepdims=True)
        # Cross-axis: each channel sees its own axis fully and `cross_axis` of the component
        # perpendicular to it (direction: the next housing axis, for determinism).
        perp = np.roll(self.axes, 1, axis=1)
        perp -= (perp * self.axes).sum(axis=1, keepdims=True) * self.axes
        norm = np.linalg.norm(perp, axis=1, keepdims=True)
        perp = np.where(norm > 1e-9, perp / np.maximum(norm, 1e-12), 0.0)
        self.projection = self.axes + model.cross_axis * perp      # (n_ch, 3)
        self.sos = sensor_sos(model, fs_hz)
        self.zi = np.zeros((ax.shape[0], self.sos.shape[0], 2))
        self.gain = 1.0 + float(sensitivity_error)
        self.noise_rms = white_noise_rms(model, fs_hz) if noise else 0.0
        self.rng = np.random.default_rng(seed)

    @property
    def n_channels(self) -> int:
        return self.projection.shape[0]

    def measure(self, accel_xyz: np.ndarray, out: np.ndarray, offset: int = 0) -> None:
        """Measure one block of housing acceleration ``(n, 3)`` [m/s^2] into
        ``out[:, offset:offset + n]`` (``out``: ``(n_ch, >= offset + n)`` float64,
        channel-major) [m/s^2]."""
        a = np.ascontiguousarray(accel_xyz, dtype=float)
        if a.ndim != 2 or a.shape[1] != 3:
            raise ValueError(f'housing acceleration has shape {a.shape}; expected (n, 3)')
        if not (out.dtype == np.float64 and out.ndim == 2 and out.shape[0] == self.n_channels
                and out.shape[1] >= offset + a.shape[0] >= a.shape[0]):
            raise ValueError(f'output buffer {out.dtype} {out.shape} cannot take '
                             f'{self.n_channels} channels x '
                             f'{a.shape[0]} samples from column {offset}')
        noise = (self.rng.normal(0.0, self.noise_rms, (a.shape[0], self.n_channels))
                 if self.noise_rms > 0
                 else np.zeros((0, 0)))
        accelerometer(a, self.projection, self.sos, self.zi, self.gain, noise,
                      self.model.range_m_s2, out, offset)

    def measure_channels(self, groups, out: np.ndarray) -> None:
        """Measure one block whose channels sit at different positions into ``out`` (``(n_ch, n)``
        float64) [m/s^2]: ``groups`` is ``[(accel_xyz (n, 3), first channel, end channel), ...]``
        covering every channel once. The noise of all channels is drawn together, as in
        :meth:`measure`."""
        n = out.shape[1]
        noise = (self.rng.normal(0.0, self.noise_rms, (n, self.n_channels)) if self.noise_rms > 0
                 else np.zeros((0, 0)))
        for accel, a, e in groups:
            x = np.ascontiguousarray(accel, dtype=float)
            if x.shape != (n, 3):
                raise ValueError(f'housing acceleration has shape {x.shape}; expected ({n}, 3)')
            accelerometer(x, self.projection[a:e], self.sos, self.zi[a:e], self.gain,
                          noise[:, a:e] if noise.size else noise, self.model.range_m_s2, out[a:e],
                          0)

    def process(self, accel_xyz: np.ndarray) -> np.ndarray:
        """Measure one block of housing acceleration ``(n, 3)`` [m/s^2]; returns ``(n, n_ch)``
        [m/s^2]."""
        out = np.empty((self.n_channels, np.shape(accel_xyz)[0]))
        self.measure(accel_xyz, out)
        return out.T
