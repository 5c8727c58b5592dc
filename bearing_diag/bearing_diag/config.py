"""The diagnostic node's parameters: the table (defaults, descriptions, ranges) and their
validation into the analysis configuration (no ROS; docs/diagnostics.md lists them).

:func:`configure` raises :class:`~bearing_common.errors.ParameterError` naming the
parameter and what is allowed (the node then exits with code 2).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Optional, Sequence, Set

from bearing_common.errors import ParameterError
from bearing_common.node import Param, bearing_parameter
from bearing_diag.dsp.analysis import (
    BAND_MODES,
    DEFAULT_KURTOGRAM_EVERY,
    DEFAULT_OVERLAP,
    AnalysisConfig,
)
from bearing_diag.dsp.detection import DetectionConfig

__all__ = ['PARAMS', 'DiagConfig', 'configure']

#: The node's parameters (docs/diagnostics.md, "Parameters", lists them; read at start-up).
PARAMS = (
    Param('bearing', 'ER16K',
          'catalog name of the monitored bearing (bearing_common/bearings.yaml, or catalog_file)'),
    Param('catalog_file', '',
          'user catalog YAML that adds or overrides bearing entries (a diagnostics-only '
          'entry needs the kinematic fields only); empty = $BEARING_CATALOG, if set'),
    Param('shaft_speed_rpm', 0.0,
          'constant shaft speed [rpm] used when no shaft_state/tachometer arrives (a speed '
          'topic overrides it); 0 = not given (then the speed is estimated from the vibration)',
          0.0, 100000.0),
    Param('accel_topics', ['accel/triaxial', 'accel/uniaxial'],
          'AccelerometerBlock topics to analyse'),
    Param('sensors', [''], 'sensor_id values to analyse; empty = all'),
    Param('channels', [''], 'channel names to analyse (e.g. drive_end); empty = all'),
    Param('window_s', 1.0, 'analysis window [s]; rounded up to a power-of-two number of samples',
          0.05, 120.0),
    Param('overlap', DEFAULT_OVERLAP,
          'overlap of consecutive windows (0..0.95) as a fraction of the actual '
          '(power-of-two) window, hop = window * (1 - overlap); -1 = automatic: '
          'clip(1 - channels x fs / 48 kS/s, 0, 0.75) per stream', -1.0, 0.95),
    Param('hop_s', 0.0, 'time between analyses [s]; 0 = from the window and overlap', 0.0, 600.0),
    Param('window', 'hann', 'window of the amplitude spectrum (scipy.signal.get_window name)'),
    Param('band_mode', 'auto',
          'envelope band: auto (kurtogram + pre-whitened, best evidence), kurtogram, whitened, '
          'fixed'),
    Param('band_low_hz', 0.0, 'fixed demodulation band, low edge [Hz] (band_mode fixed)', 0.0,
          1e6),
    Param('band_high_hz', 0.0, 'fixed demodulation band, high edge [Hz] (band_mode fixed)', 0.0,
          1e6),
    Param('kurtogram_every', DEFAULT_KURTOGRAM_EVERY,
          'recompute the kurtogram band every N windows (and at once '
          'when rms or kurtosis change)', 1, 1000),
    Param('snr_db', 8.0, 'fault line over local median floor of the SES [dB]', 0.0, 60.0),
    Param('harmonics', 3, 'harmonics of each fault frequency searched', 1, 10),
    Param('min_harmonics', 2, 'harmonics found (fundamental included) for evidence', 1, 10),
    Param('slip_tolerance', 0.03, 'relative search below the kinematic frequency (slip) [-]',
          0.001, 0.19),
    Param('persistence', 2,
          'evidence before a fault is reported, in windows\' worth (accumulated over '
          'windows)', 1, 100),
    Param('order_max', 40.0, 'highest order of the order spectrum [orders]', 1.0, 500.0),
    Param('speed_search_min_hz', 1.0, 'tacho-less speed estimate: lowest shaft frequency [Hz]',
          0.1, 1000.0),
    Param('speed_search_max_hz', 40.0,
          'tacho-less speed estimate: highest shaft frequency [Hz] (keep mains '
          'and 2-pole motor lines at 50/60 Hz out when the shaft is slower)', 0.2, 2000.0),
    Param('stale_timeout_s', 2.0, 'data or speed older than this is STALE on /diagnostics [s]',
          0.1, 600.0),
    Param('diagnostics_period_s', 1.0, 'period of /diagnostics [s]', 0.05, 60.0),
    Param('queue_depth', 200,
          'subscription depth of each accel topic [blocks]; deep enough that a long analysis '
          'window never makes the node drop blocks of a faster-than-real-time stream', 1, 100000),
    Param('hardware_id', '',
          'hardware_id of the /diagnostics statuses (the rig); empty = the node namespace '
          '(rig1 under /rig1, rig in the root namespace)'),
    Param('publish_spectra', True,
          'publish spectrum/envelope_spectrum/order_spectrum (off: detections only)'),
)


@dataclass(frozen=True)
class DiagConfig:
    """The validated parameters the node runs with."""

    bearing: object                       # bearing_common.catalog.Bearing
    analysis: AnalysisConfig
    hop_s: Optional[float]                # None: from the overlap, per stream
    fault_orders: Dict[str, float]
    sensors: Set[str]                     # sensor_id filter; empty = all
    channels: Optional[Sequence[str]]     # channel filter; None = all


def configure(p: dict) -> DiagConfig:
    """Validate the parameter values ``p`` (name -> value, every name of :data:`PARAMS`)."""
    bearing = bearing_parameter(p['bearing'], p['catalog_file'])
    from scipy.signal import get_window
    try:
        get_window(p['window'], 8)
    except (ValueError, TypeError):
        raise ParameterError(f"parameter 'window': {p['window']!r} is not a scipy.signal window; "
                             "use e.g. hann, hamming, flattop, boxcar") from None
    if p['band_mode'] not in BAND_MODES:
        raise ParameterError(
            f"parameter 'band_mode': {p['band_mode']!r}; use one of {', '.join(BAND_MODES)}")
    if p['band_mode'] == 'fixed' and not (p['band_low_hz'] < p['band_high_hz']):
        raise ParameterError("parameters 'band_low_hz'/'band_high_hz': band_mode fixed needs "
                             f"band_low_hz < band_high_hz (got {p['band_low_hz']}, "
                             f"{p['band_high_hz']})")
    if p['min_harmonics'] > p['harmonics']:
        raise ParameterError(f"parameter 'min_harmonics' ({p['min_harmonics']}) must not exceed "
                             f"'harmonics' ({p['harmonics']})")
    if p['speed_search_min_hz'] >= p['speed_search_max_hz']:
        raise ParameterError("parameters 'speed_search_min_hz' < 'speed_search_max_hz' required")
    if not p['accel_topics'] or not all(p['accel_topics']):
        raise ParameterError("parameter 'accel_topics': give at least one topic name")
    det = DetectionConfig(harmonics=p['harmonics'], min_harmonics=p['min_harmonics'],
                          snr_db=p['snr_db'], slip_tolerance=p['slip_tolerance'],
                          persistence=p['persistence'])
    cfg = AnalysisConfig(window_s=p['window_s'], window=p['window'], band_mode=p['band_mode'],
                         band_low_hz=p['band_low_hz'], band_high_hz=p['band_high_hz'],
                         order_max=p['order_max'], detection=det)
    try:
        cfg.validate()
    except ValueError as exc:
        raise ParameterError(f'parameter {exc}') from None
    return DiagConfig(bearing, cfg, p['hop_s'] if p['hop_s'] > 0 else None, bearing.fault_orders(),
                      {s for s in p['sensors'] if s}, [c for c in p['channels'] if c] or None)
