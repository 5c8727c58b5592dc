"""The diagnostic node's output messages, built from the dsp results (message types only, no
rclpy).

One function per message: :func:`spectrum`, :func:`order_track`, :func:`fault_detection`,
and :func:`diagnostic_array` from the plain :class:`~bearing_diag.status.Status` list
(:func:`bearing_common.status.diagnostic_array`, shared with the simulation).
Frequencies in Hz, speeds in rad/s, stamps = the window's first sample.
"""

from __future__ import annotations

import array
import math

import numpy as np
from std_msgs.msg import Header

from bearing_common.status import diagnostic_array
from bearing_diag.dsp.analysis import Detection, WindowResult
from bearing_msgs.msg import FaultDetection, OrderTrack, Spectrum

__all__ = ['f32', 'spectrum', 'order_track', 'fault_detection', 'diagnostic_array']


def f32(a) -> array.array:
    """float32[] field from a numpy array without the element-wise copy of rclpy."""
    return array.array('f', np.asarray(a).astype(np.float32, copy=False).tobytes())


def spectrum(stamp, sensor: str, channel: str, kind: int, axis: int, ax, values, res: WindowResult,
             window: str, overlap: float, band: bool = False) -> Spectrum:
    """One channel's spectrum of a window; ``band``: set the demodulation band (envelope)."""
    m = Spectrum(header=Header(stamp=stamp), kind=kind, axis=axis, sensor_id=sensor,
                 channel_name=channel)
    m.axis_start = float(ax[0])
    m.axis_resolution = float(ax[1] - ax[0])
    m.values = f32(values)
    m.window = window if kind == Spectrum.KIND_AMPLITUDE else 'hann'
    m.window_duration_s = float(res.n / res.fs)
    m.averages = 1
    m.overlap = float(overlap)
    m.shaft_speed_rad_s = float(2.0 * math.pi * res.shaft_hz)
    if band:
        m.band_low_hz, m.band_high_hz = float(res.band[0]), float(res.band[1])
    return m


def order_track(stamp, sensor: str, channel: str, c: int, res: WindowResult) -> OrderTrack:
    """Order tracks of channel ``c`` of a window."""
    m = OrderTrack(header=Header(stamp=stamp), sensor_id=sensor, channel_name=channel,
                   shaft_speed_rad_s=2.0 * math.pi * res.shaft_hz)
    m.order_names = list(res.order_tracks)
    m.orders = [float(v[0]) for v in res.order_tracks.values()]
    m.amplitudes = f32([v[1][c] for v in res.order_tracks.values()])
    return m


def fault_detection(det: Detection, stamp, bearing: str, sensor: str,
                    shaft_hz: float) -> FaultDetection:
    """FaultDetection of one Detection (evidence in Hz; error_pct against the kinematic
    frequency)."""
    ev = det.evidence
    m = FaultDetection(header=Header(stamp=stamp), fault_type=det.fault_type, bearing=bearing,
                       sensor_id=sensor, channel_name=det.channel, detected=bool(det.detected),
                       consecutive_windows=int(det.consecutive_windows),
                       shaft_speed_rad_s=2.0 * math.pi * shaft_hz,
                       expected_hz=float(ev.expected_hz))
    mhz = ev.measured_hz if ev.harmonics_found else 0.0
    m.measured_hz = float(mhz)
    m.error_pct = (float(100.0 * (mhz - ev.expected_hz) / ev.expected_hz) if mhz and ev.expected_hz
                   else 0.0)
    m.harmonics_searched = len(ev.lines)
    m.harmonics_found = ev.harmonics_found
    fund = ev.lines[0] if ev.lines else None
    m.amplitude = float(fund.amplitude) if fund else 0.0
    m.snr_db = float(fund.snr_db) if fund and math.isfinite(fund.snr_db) else 0.0
    m.confidence = float(ev.confidence)
    m.band_low_hz, m.band_high_hz = float(det.band[0]), float(det.band[1])
    m.reason = ev.reason
    return m
