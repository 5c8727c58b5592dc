"""Real bearing recordings (CWRU .mat, MFPT .mat, generic CSV/WAV + YAML) as SI streams.

A :class:`Recording` holds what a bag of the suite carries: accelerometer streams in
m/s^2 with their sample rates, the (constant) shaft speed in rad/s, the catalog bearing,
the fault label and load, and where the data came from. Acceleration in g is converted
with the standard gravity g_n = 9.80665 m/s^2 (BIPM SI brochure, 9th ed., 2019).

References
----------
Case Western Reserve University Bearing Data Center, https://engineering.case.edu/bearingdatacenter
E. Bechhoefer, "Condition Based Maintenance Fault Database for Testing of Diagnostic and
Prognostics Algorithms", MFPT Society, 2013 (licence CC BY-NC-SA 4.0).
"""

from __future__ import annotations

import csv
import hashlib
import io
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np
import yaml

from bearing_common.catalog import (
    CONDITIONS,
    DATASETS_CATALOG_PATH,
    CatalogError,
    catalog_files,
    load_bearing,
)
from bearing_common.units import (  # noqa: F401
    INCH_M,
    LBF_N,
    RAD_S_PER_RPM,
    STANDARD_GRAVITY_M_S2,
    g_to_m_s2,
    rad_s_to_rpm,
    rpm_to_rad_s,
    seconds_to_ns,
)

from .errors import BagError


@dataclass
class Stream:
    """One accelerometer stream (one topic of AccelerometerBlock messages)."""

    sensor_id: str
    frame_id: str
    channel_names: List[str]
    channel_axes: List[str]
    sample_rate_hz: float
    data_m_s2: np.ndarray            # shape (channels, samples), m/s^2

    @property
    def topic(self) -> str:
        return f'accel/{self.sensor_id}'

    @property
    def num_samples(self) -> int:
        return int(self.data_m_s2.shape[1])

    @property
    def duration_s(self) -> float:
        return self.num_samples / self.sample_rate_hz


@dataclass
class Recording:
    """A constant-speed bearing recording in SI units, with its labels and provenance."""

    streams: List[Stream]
    shaft_speed_rad_s: float
    bearing: str                      # catalog name
    condition: str                    # one of CONDITIONS
    defect_diameter_m: float = 0.0
    load: str = ''                    # as the data set states it, e.g. '0 hp', '25 lbf'
    shaft_id: str = 'monitored'
    provenance: Dict[str, str] = field(default_factory=dict)
    ratio_to_motor: float = 0.0       # shaft speed / motor speed; 0 = unknown
    #: once-per-rev (or N-per-rev) pulse times [s from the first sample] of a tachometer
    #: channel, or None; the converter writes them to ``tachometer`` (no constant shaft_state)
    tach_pulses_s: Optional[np.ndarray] = None
    pulses_per_revolution: int = 1
    #: measured shaft speed (t [s from the first sample], speed [rad/s]) of a speed channel,
    #: or None; the converter writes ``shaft_state`` from it (angle = its integral)
    speed_profile: Optional[Tuple[np.ndarray, np.ndarray]] = None
    start_time_ns: Optional[int] = None   # time of the first sample [ns since the Unix
                                          # epoch] if the source gives it
    #: channel -> catalog name of the bearing that channel's sensor sits on, where the data
    #: set says so (CWRU: drive_end and fan_end); a channel not in it (or an empty map) is on
    #: ``bearing``. Analysis per bearing uses it (bearing_diag.batch), as one diagnostic node
    #: per bearing would on a live rig.
    channel_bearings: Dict[str, str] = field(default_factory=dict)

    @property
    def shaft_hz(self) -> float:
        """Shaft speed [Hz] (revolutions per second)."""
        return self.shaft_speed_rad_s / (2 * math.pi)

    def channel(self, name: str) -> Tuple[np.ndarray, float]:
        """One channel: (samples [m/s^2], sample rate [Hz]), from whichever stream has it.

        Raises
        ------
        BagError
            When no stream has a channel ``name`` (the message lists the channels).
        """
        for s in self.streams:
            if name in s.channel_names:
                return s.data_m_s2[s.channel_names.index(name)], s.sample_rate_hz
        have = [c for s in self.streams for c in s.channel_names]
        raise BagError(f'no channel {name!r} in the recording; channels: {", ".join(have)}')

    def custom_data(self) -> Dict[str, str]:
        """String map for metadata.yaml ``custom_data`` and the MCAP ``bearing_rig`` record."""
        d = {'bearing': self.bearing, 'condition': self.condition,
             'fault_label': self.provenance.get('fault_label', self.condition),
             'defect_diameter_m': repr(float(self.defect_diameter_m)), 'load': self.load,
             'shaft_speed_rad_s': repr(float(self.shaft_speed_rad_s)),
             'shaft_speed_rpm': repr(round(rad_s_to_rpm(self.shaft_speed_rad_s), 6)),
             'shaft_id': self.shaft_id,
             'speed_source': ('tachometer' if self.tach_pulses_s is not None else
                              'speed channel' if self.speed_profile is not None else 'constant')}
        for s in self.streams:
            d[f'sample_rate_hz.{s.sensor_id}'] = repr(float(s.sample_rate_hz))
            d[f'channels.{s.sensor_id}'] = ','.join(s.channel_names)
        if self.channel_bearings:
            d['channel_bearings'] = format_channel_bearings(self.channel_bearings)
        d.update({f'provenance.{k}': str(v) for k, v in self.provenance.items()})
        return d


def format_channel_bearings(m: Dict[str, str]) -> str:
    """``{'drive_end': 'SKF_6205_2RS', ...}`` -> ``'drive_end=SKF_6205_2RS,...'`` (custom_data
    text)."""
    return ','.join(f'{c}={b}' for c, b in m.items())


def channel_bearings(custom: Dict[str, str]) -> Dict[str, str]:
    """The channel -> bearing map of a bag's ``custom_data`` (empty: every channel on its
    ``bearing``).

    From its ``channel_bearings`` entry; a CWRU bag written before that entry existed gets the
    CWRU rig's map (:data:`CWRU_CHANNEL_BEARINGS`) for the channels it has.
    """
    text = custom.get('channel_bearings', '')
    if text:
        pairs = [p.split('=', 1) for p in text.split(',') if p]
        if any(len(p) != 2 or not p[0] or not p[1] for p in pairs):
            raise BagError(f'custom_data channel_bearings {text!r} is not channel=bearing,...')
        return dict(pairs)
    if custom.get('provenance.dataset', '').startswith('CWRU'):
        have = {c for k, v in custom.items() if k.startswith('channels.') for c in v.split(',')}
        return {c: b for c, b in CWRU_CHANNEL_BEARINGS.items() if c in have}
    return {}


_MAT_CREATED_RE = re.compile(rb'Created on: (\w{3} \w{3} [ \d]\d \d\d:\d\d:\d\d \d{4})')


def mat_created_ns(path) -> Optional[int]:
    """The ``Created on:`` time of a MATLAB 5 MAT-file's text header [ns since the epoch].

    The 116-byte header says when the file was written, e.g. ``MATLAB 5.0 MAT-file,
    Platform: PCWIN, Created on: Mon Jan 31 13:59:43 2000``, in the local time of the
    writing PC with no zone: read as UTC. None when the header has no such field.
    """
    from datetime import datetime, timezone
    with open(path, 'rb') as f:
        m = _MAT_CREATED_RE.search(f.read(116))
    if not m:
        return None
    t = datetime.strptime(m.group(1).decode('ascii'), '%a %b %d %H:%M:%S %Y')
    return int(t.replace(tzinfo=timezone.utc).timestamp()) * 1_000_000_000


def _iso_utc(t_ns: int) -> str:
    from datetime import datetime, timezone
    return datetime.fromtimestamp(t_ns // 1_000_000_000, timezone.utc).isoformat()


def _start_time_from_meta(meta_path: Path, value) -> int:
    """YAML ``start_time`` (ISO 8601, zone optional = UTC, or seconds since the epoch) -> ns."""
    from datetime import datetime, timedelta, timezone
    t = value
    if isinstance(t, str):
        try:
            t = datetime.fromisoformat(t.strip())
        except ValueError:
            t = None
    if isinstance(t, datetime):
        if t.tzinfo is None:
            t = t.replace(tzinfo=timezone.utc)
        ns = (t - datetime(1970, 1, 1, tzinfo=timezone.utc)) // timedelta(microseconds=1) * 1000
    elif isinstance(t, (int, float)) and not isinstance(t, bool) and math.isfinite(t):
        ns = seconds_to_ns(t)
    else:
        raise BagError(f'{meta_path}: start_time {value!r} is neither an ISO 8601 time '
                       '(e.g. 2024-05-17T09:30:00Z) nor seconds since the Unix epoch')
    if ns <= 0:
        raise BagError(f'{meta_path}: start_time {value!r} must be after 1970-01-01 '
                       '(ROS reads time 0 as "not set")')
    return ns


def block_bounds(num_samples: int, sample_rate_hz: float,
                 block_duration_s: float = 0.1) -> List[Tuple[int, int]]:
    """Split a stream into consecutive blocks of ``round(fs * block_duration_s)`` samples.

    Returns
    -------
    list of (first_sample_index, num_samples)
        Covering ``[0, num_samples)`` without gap or overlap; the last block may be shorter.
    """
    if not (sample_rate_hz > 0 and math.isfinite(sample_rate_hz)):
        raise BagError(f'sample rate {sample_rate_hz!r} Hz must be a finite number > 0')
    n = max(1, int(round(sample_rate_hz * block_duration_s)))
    return [(i, min(n, num_samples - i)) for i in range(0, num_samples, n)]


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _check_finite(path: Path, name: str, x: np.ndarray) -> None:
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        raise BagError(f'{path}: channel {name} has {bad.size} non-finite samples (first at '
                       f'index {bad[0]}); clean or cut the recording before converting')


def converter_catalogs(extra_catalog=None) -> List[Path]:
    """User catalog files the converters read: the packaged data-set catalog
    (``bearing_common/datasets.yaml``: CWRU fan end, IMS) and then ``extra_catalog``
    (a path or list; None: ``$BEARING_CATALOG``), later files winning."""
    return [DATASETS_CATALOG_PATH] + catalog_files(extra_catalog)


def _check_bearing(path: Path, name: str, extra_catalog=None) -> None:
    try:
        load_bearing(name, extra_catalog=converter_catalogs(extra_catalog))
    except CatalogError as exc:
        raise BagError(f'{path}: {exc}') from None


def _loadmat(path: Path) -> dict:
    from scipy.io import loadmat
    from scipy.io.matlab import MatReadError
    try:
        return loadmat(str(path), squeeze_me=True, struct_as_record=False)
    except (OSError, ValueError, NotImplementedError, TypeError, MatReadError) as exc:
        raise BagError(f'{path}: cannot read as a MATLAB .mat file ({exc}); give a CWRU or MFPT '
                       '.mat file (MATLAB v5-v7.2), or export the data as CSV with a metadata '
                       'YAML') from None


_CWRU_RE = re.compile(r'^(?P<fs>\d+)k_(?P<end>Drive_End|Fan_End)_(?P<fault>(?P<kind>OR|IR|B)'
                      r'(?P<size>\d{3})(?:@(?P<clock>\d+))?)_(?P<hp>\d)_(?P<rec>\d+)\.mat$')
_CWRU_NORMAL_RE = re.compile(r'^normal_(?P<hp>\d)_(?P<rec>\d+)\.mat$')
_CWRU_KIND = {'OR': 'outer_race', 'IR': 'inner_race', 'B': 'ball'}


#: Bearing whose fault a CWRU record holds, by the end in its file name.
CWRU_BEARINGS = {'Drive_End': 'SKF_6205_2RS', 'Fan_End': 'SKF_6203_2RS'}
#: The CWRU test stand's accelerometers: drive_end on the drive-end bearing's housing, fan_end
#: on the fan-end bearing's (base sits on the base plate, on no bearing).
CWRU_CHANNEL_BEARINGS = {'drive_end': CWRU_BEARINGS['Drive_End'],
                         'fan_end': CWRU_BEARINGS['Fan_End']}


def load_cwru(path, extra_catalog=None) -> Recording:
    """A CWRU Bearing Data Center ``.mat`` file as a :class:`Recording`.

    File names ``<fs>k_<Drive|Fan>_End_<fault>_<HP>_<record>.mat`` (e.g.
    ``12k_Drive_End_OR007@6_0_130.mat``) or ``normal_<HP>_<record>.mat`` (48 kHz).
    Variables ``X<rec>_DE_time``, ``X<rec>_FE_time``, ``X<rec>_BA_time`` [g] become the
    channels ``drive_end``, ``fan_end``, ``base`` of stream ``uniaxial``; ``X<rec>RPM``
    is the motor speed (both bearings sit on the motor shaft). Bearing: the one with the
    seeded fault, SKF_6205_2RS for drive-end records (and the normal ones), SKF_6203_2RS
    (from ``bearing_common/datasets.yaml``) for fan-end records; the channel on it is in
    ``provenance['fault_channel']`` (``drive_end`` / ``fan_end``).
    """
    path = Path(path)
    m = _CWRU_RE.match(path.name)
    normal = _CWRU_NORMAL_RE.match(path.name)
    if not (m or normal):
        raise BagError(f'{path}: not a CWRU file name (<fs>k_Drive_End_<fault>_<HP>_<rec>.mat or '
                       'normal_<HP>_<rec>.mat); use the generic route (CSV/WAV + YAML) instead')
    d = _loadmat(path)
    g = (m or normal).groupdict()
    rec = int(g['rec'])
    fs = 48000.0 if normal else float(g['fs']) * 1000.0
    chans, names = [], []
    for key, name in (('DE', 'drive_end'), ('FE', 'fan_end'), ('BA', 'base')):
        v = d.get(f'X{rec:03d}_{key}_time')
        if v is None:
            continue
        x = np.asarray(v, dtype=np.float64).ravel()
        _check_finite(path, name, x)
        chans.append(x)
        names.append(name)
    end = 'Drive_End' if normal else g['end']
    want, key = ('drive_end', 'DE') if end == 'Drive_End' else ('fan_end', 'FE')
    if want not in names:
        raise BagError(f'{path}: no variable X{rec:03d}_{key}_time; not a CWRU '
                       f'{end.replace("_", "-").lower()} record')
    bearing = CWRU_BEARINGS[end]
    _check_bearing(path, bearing, extra_catalog)
    n = min(len(c) for c in chans)
    rpm = d.get(f'X{rec:03d}RPM')
    if rpm is None:
        raise BagError(f'{path}: no variable X{rec:03d}RPM (shaft speed); give the speed with '
                       'the generic route')
    rpm = float(np.asarray(rpm).ravel()[0])
    if normal:
        condition, size, label = 'healthy', 0.0, 'normal'
    else:
        condition = _CWRU_KIND[g['kind']]
        size = int(g['size']) * 1e-3 * INCH_M
        label = g['fault']
    data = g_to_m_s2(np.vstack([c[:n] for c in chans]))
    prov = {'dataset': 'CWRU Bearing Data Center', 'source_file': path.name,
            'source_sha256': _sha256(path), 'fault_label': label,
            'url': 'https://engineering.case.edu/bearingdatacenter',
            'units_in_source': 'g', 'conversion': 'm/s^2 = g * 9.80665',
            'sensor_position': 'housing at 12 o\'clock (base: on the base plate)',
            'fault_channel': want, 'end': end,
            'note': ('drive_end sits on the SKF 6205-2RS, fan_end on the SKF 6203-2RS; the fault '
                     f'is in the {end.replace("_", "-").lower()} bearing')}
    start = _mat_start(path, prov)
    stream = Stream('uniaxial', 'housing', names, ['+z'] * len(names), fs, data)
    return Recording([stream], rpm_to_rad_s(rpm), bearing, condition, size,
                     f'{int(g["hp"])} hp', 'motor', prov, ratio_to_motor=1.0,
                     start_time_ns=start,
                     channel_bearings={c: b for c,
                                       b in CWRU_CHANNEL_BEARINGS.items() if c in names})


def _mat_start(path: Path, prov: Dict[str, str]) -> Optional[int]:
    start = mat_created_ns(path)
    if start is not None:
        prov['start_time'] = _iso_utc(start)
        prov['start_time_source'] = ('MAT-file header "Created on" (local time of the '
                                     'writing PC, no zone given: read as UTC)')
    return start


_MFPT_KIND = (('OuterRace', 'outer_race'), ('InnerRace', 'inner_race'), ('baseline', 'healthy'),
              ('Baseline', 'healthy'))


def load_mfpt(path, extra_catalog=None) -> Recording:
    """An MFPT fault database ``.mat`` file (struct ``bearing``: gs [g], sr [Hz], rate [Hz],
    load [lbf]) as a :class:`Recording` with one channel ``radial``. Bearing: MFPT_NICE.

    The data are CC BY-NC-SA 4.0: do not commit them or bags made from them.
    """
    path = Path(path)
    d = _loadmat(path)
    b = d.get('bearing')
    if b is None or not all(hasattr(b, k) for k in ('gs', 'sr', 'rate')):
        raise BagError(f'{path}: no struct bearing with gs, sr, rate; not an MFPT fault '
                       'database file')
    x = np.asarray(b.gs, dtype=np.float64).ravel()
    _check_finite(path, 'radial', x)
    fs = float(np.asarray(b.sr).ravel()[0])
    shaft_hz = float(np.asarray(b.rate).ravel()[0])
    load_lbf = float(np.asarray(getattr(b, 'load', 0)).ravel()[0]) if hasattr(b, 'load') else 0.0
    condition = next((c for k, c in _MFPT_KIND if k in path.name), 'healthy')
    prov = {'dataset': 'MFPT Condition Based Maintenance Fault Database', 'source_file': path.name,
            'source_sha256': _sha256(path), 'fault_label': path.stem,
            'licence': 'CC BY-NC-SA 4.0 (do not redistribute)',
            'units_in_source': 'g', 'conversion': 'm/s^2 = g * 9.80665',
            'load_n': repr(load_lbf * LBF_N)}
    start = _mat_start(path, prov)
    stream = Stream('uniaxial', 'housing', ['radial'], ['+z'], fs, g_to_m_s2(x[None, :]))
    return Recording([stream], 2 * math.pi * shaft_hz, 'MFPT_NICE', condition, 0.0,
                     f'{load_lbf:g} lbf', 'monitored', prov, start_time_ns=start)


SPEED_UNITS = {'rpm': RAD_S_PER_RPM, 'Hz': 2 * math.pi, 'rad/s': 1.0}
_DELIMITERS = ',;\t '


def read_delimited(path: Path) -> Tuple[np.ndarray, Optional[List[str]], str]:
    """Numbers of a delimited text file: ``(array (rows, columns), header or None, delimiter)``.

    The delimiter (``,``, ``;``, tab or spaces) is sniffed from the first lines
    (:class:`csv.Sniffer`); the first line is a header only when one of its fields is not a
    number, never because it failed to split. A line that is not numbers raises
    :class:`BagError` quoting its line number in the file (1 = the first line).
    """
    try:
        text = path.read_text(encoding='utf-8-sig')
    except (OSError, UnicodeDecodeError) as exc:
        raise BagError(f'{path}: cannot read as text ({exc}); give a CSV/TSV of numbers or a WAV '
                       'file') from None
    lines = text.splitlines()
    first_nonblank = next((k for k, ln in enumerate(lines) if ln.strip()), None)
    if first_nonblank is None:
        raise BagError(f'{path}: the file is empty; it needs one column of samples per channel')
    sample = '\n'.join(lines[first_nonblank:first_nonblank + 20])
    try:
        delim = csv.Sniffer().sniff(sample, delimiters=_DELIMITERS).delimiter
    except csv.Error:
        delim = next((d for d in '\t;,' if d in sample), ' ')
    split = (lambda ln: ln.split()) if delim == ' ' else (
        lambda ln: [v.strip() for v in ln.split(delim)])

    def numeric(fields):
        try:
            [float(v) for v in fields]
            return True
        except ValueError:
            return False

    head = split(lines[first_nonblank])
    header = None if numeric(head) else head
    start = first_nonblank + (1 if header is not None else 0)
    body = [(k, ln) for k, ln in enumerate(lines[start:], start + 1) if ln.strip()]
    if not body:
        raise BagError(f'{path}: no data lines: line {start} ({lines[start - 1].strip()[:60]!r}) '
                       'reads as a header and nothing follows; the file needs one column of '
                       'numbers per channel')
    try:
        arr = np.loadtxt(io.StringIO('\n'.join(ln for _, ln in body)),
                         delimiter=None if delim == ' ' else delim, ndmin=2, dtype=np.float64)
    except ValueError:
        width = len(split(body[0][1]))
        for k, ln in body:
            f = split(ln)
            if len(f) != width:
                raise BagError(f'{path}: line {k} has {len(f)} columns, line {body[0][0]} has '
                               f'{width} (delimiter {delim!r}); every line needs the same '
                               'columns') from None
            if not numeric(f):
                raise BagError(f'{path}: line {k} is not numbers ({ln.strip()[:60]!r}, delimiter '
                               f'{delim!r}); only the first line may be a header of channel '
                               'names') from None
        raise
    if header is not None and len(header) != arr.shape[1]:
        raise BagError(f'{path}: the header (line {first_nonblank + 1}) names {len(header)} '
                       f'columns, the data have {arr.shape[1]} (delimiter {delim!r})')
    return arr, header, delim


def tach_pulse_times(x, fs: float, threshold: Optional[float] = None,
                     hysteresis: float = 0.1) -> np.ndarray:
    """Rising-edge times [s from the first sample] of a tachometer (key-phasor) signal.

    A pulse is a crossing of ``threshold`` (default: midway between the signal's 1st and
    99th percentile) upwards that reaches ``threshold + hysteresis x range`` after having
    been below ``threshold - hysteresis x range`` (a Schmitt trigger, so noise on a flat
    top or bottom gives no extra pulse). The time is interpolated linearly between the
    two samples around the crossing.
    """
    x = np.asarray(x, dtype=np.float64)
    lo_p, hi_p = np.percentile(x, [1, 99])
    span = hi_p - lo_p
    if not span > 0:
        return np.zeros(0)
    thr = 0.5 * (lo_p + hi_p) if threshold is None else float(threshold)
    hi, lo = thr + hysteresis * span, thr - hysteresis * span
    # Schmitt trigger state, vectorised: the last decisive sample (above hi or below lo) wins
    decisive = np.flatnonzero((x > hi) | (x < lo))
    if decisive.size == 0:
        return np.zeros(0)
    state = (x[decisive] > hi).astype(np.int8)
    edges = decisive[1:][np.diff(state) == 1]          # first sample above hi after a low
    up = np.flatnonzero((x[:-1] <= thr) & (x[1:] > thr)) + 1   # samples just above thr
    k = up[np.searchsorted(up, edges, side='right') - 1]
    frac = (thr - x[k - 1]) / (x[k] - x[k - 1])
    return (k - 1 + frac) / fs


def _speed_from_pulses(pulses_s: np.ndarray, ppr: int, path: Path) -> float:
    if pulses_s.size < 2:
        raise BagError(f'{path}: the tachometer channel has {pulses_s.size} pulse(s); it needs '
                       'at least 2 (check tach_column, tach_threshold)')
    return 2 * math.pi / ppr * (pulses_s.size - 1) / (pulses_s[-1] - pulses_s[0])


def load_generic(data_path, meta_path, extra_catalog=None) -> Recording:
    """A CSV or WAV recording described by a small YAML file, as a :class:`Recording`.

    YAML keys: ``bearing`` (catalog name; user catalogs see ``extra_catalog``),
    ``condition`` (healthy/outer_race/inner_race/ball), the speed (one of
    ``shaft_speed_rpm``, ``shaft_hz``, ``tach_column``, ``speed_column``), ``units`` (``g``
    or ``m/s^2``, default g), ``sample_rate_hz`` (CSV: required; WAV: checked against the
    file), ``scale`` (units per count, WAV integer data; default 1), optional
    ``channel_names``, ``sensor_id`` (default ``uniaxial``), ``load``, ``defect_diameter_m``,
    ``provenance`` (text or map), ``start_time`` (time of the first sample: ISO 8601, UTC
    if no zone, or seconds since the Unix epoch).

    Speed and tachometer columns (not accelerometer channels): ``tach_column`` names the
    column of key-phasor pulses (``pulses_per_revolution``, default 1; ``tach_threshold``,
    default midway), which the converter writes to ``tachometer``; ``speed_column`` names
    a column of shaft speed in ``speed_units`` (rpm, Hz or rad/s; default rpm), written to
    ``shaft_state``. A column is named by its channel name or its 0-based index.
    CSV/TSV: one column per channel, optional header row of channel names, delimiter
    ``,``, ``;``, tab or spaces (sniffed).
    """
    data_path, meta_path = Path(data_path), Path(meta_path)
    try:
        meta = yaml.safe_load(meta_path.read_text(encoding='utf-8')) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise BagError(f'{meta_path}: cannot read the metadata YAML ({exc})') from None
    if not isinstance(meta, dict):
        raise BagError(f'{meta_path}: must be a YAML map of keys (bearing, condition, ...)')
    known = {'bearing', 'condition', 'shaft_speed_rpm', 'shaft_hz', 'units', 'sample_rate_hz',
             'scale',
             'channel_names', 'channel_axes', 'sensor_id', 'frame_id', 'load', 'defect_diameter_m',
             'provenance', 'shaft_id', 'ratio_to_motor', 'tach_column', 'pulses_per_revolution',
             'tach_threshold', 'speed_column', 'speed_units', 'start_time'}
    unknown = sorted(set(map(str, meta)) - known)
    if unknown:
        raise BagError(f'{meta_path}: unknown key(s) {", ".join(unknown)}; the keys are '
                       f'{", ".join(sorted(known))} (docs/bags.md)')

    def need(key):
        if key not in meta:
            raise BagError(f'{meta_path}: missing key {key!r}; see docs/bags.md for the keys')
        return meta[key]

    bearing = str(need('bearing'))
    _check_bearing(meta_path, bearing, extra_catalog)
    condition = str(need('condition'))
    if condition not in CONDITIONS:
        raise BagError(f'{meta_path}: condition {condition!r} is not one of '
                       f'{", ".join(CONDITIONS)}')
    speed = None
    if 'shaft_speed_rpm' in meta:
        speed = rpm_to_rad_s(float(meta['shaft_speed_rpm']))
    elif 'shaft_hz' in meta:
        speed = 2 * math.pi * float(meta['shaft_hz'])
    elif 'tach_column' not in meta and 'speed_column' not in meta:
        raise BagError(f'{meta_path}: give the shaft speed as shaft_speed_rpm or shaft_hz, or '
                       'name a tach_column or speed_column of the data file')
    if speed is not None and not (math.isfinite(speed) and speed > 0):
        raise BagError(f'{meta_path}: shaft speed must be a finite number > 0')
    units = str(meta.get('units', 'g'))
    if units not in ('g', 'm/s^2'):
        raise BagError(f'{meta_path}: units {units!r} must be g or m/s^2')
    scale = float(meta.get('scale', 1.0))
    suffix = data_path.suffix.lower()
    fs_meta = meta.get('sample_rate_hz')
    header: Optional[List[str]] = None
    try:
        if suffix == '.wav':
            from scipy.io import wavfile
            fs, arr = wavfile.read(str(data_path))
            arr = np.asarray(arr, dtype=np.float64)
            if fs_meta is not None and abs(float(fs_meta) - fs) > 1e-9:
                raise BagError(f'{meta_path}: sample_rate_hz {fs_meta} differs from the WAV '
                               f'file\'s {fs} Hz')
            fs = float(fs)
        elif suffix in ('.csv', '.txt', '.tsv', '.dat'):
            if fs_meta is None:
                raise BagError(f'{meta_path}: missing key \'sample_rate_hz\' (required for CSV: '
                               'the sample rate of the data file [Hz])')
            fs = float(fs_meta)
            arr, header, _ = read_delimited(data_path)
        else:
            raise BagError(f'{data_path}: unsupported file type {suffix!r}; use .csv, .tsv, .txt '
                           'or .wav')
    except (OSError, ValueError) as exc:
        raise BagError(f'{data_path}: cannot read ({exc})') from None
    if not (math.isfinite(fs) and fs > 0):
        raise BagError(f'{meta_path}: sample_rate_hz {fs!r} must be a finite number > 0')
    if arr.ndim == 1:
        arr = arr[:, None]
    raw = arr.T
    names = [str(n) for n in (
        meta.get('channel_names') or header or [f'ch{i}' for i in range(raw.shape[0])])]
    if len(names) != raw.shape[0]:
        raise BagError(f'{meta_path}: {len(names)} channel_names for {raw.shape[0]} data columns')

    def column(key):
        v = meta[key]
        if isinstance(v, int) and not isinstance(v, bool) and 0 <= v < len(names):
            return v
        if str(v) in names:
            return names.index(str(v))
        raise BagError(f'{meta_path}: {key} {v!r} is not a column of {data_path.name} (columns: '
                       f'{", ".join(names)}; give a name or a 0-based index)')

    special = {}
    for key in ('tach_column', 'speed_column'):
        if key in meta:
            special[key] = column(key)
    accel = [i for i in range(raw.shape[0]) if i not in special.values()]
    if not accel:
        raise BagError(f'{meta_path}: no accelerometer column left besides the tach/speed '
                       'column(s)')
    for i in range(raw.shape[0]):
        _check_finite(data_path, names[i], raw[i])
    x = raw[accel] * scale
    if units == 'g':
        x = g_to_m_s2(x)
    tach = profile = None
    ppr = int(meta.get('pulses_per_revolution', 1))
    if ppr < 1:
        raise BagError(f'{meta_path}: pulses_per_revolution {ppr} must be >= 1')
    if 'tach_column' in special:
        thr = meta.get('tach_threshold')
        tach = tach_pulse_times(raw[special['tach_column']], fs,
                                None if thr is None else float(thr))
        if speed is None:
            speed = _speed_from_pulses(tach, ppr, data_path)
    if 'speed_column' in special:
        su = str(meta.get('speed_units', 'rpm'))
        if su not in SPEED_UNITS:
            raise BagError(
                f'{meta_path}: speed_units {su!r} must be one of {", ".join(SPEED_UNITS)}')
        w = raw[special['speed_column']] * SPEED_UNITS[su]
        if np.any(w < 0):
            raise BagError(f'{data_path}: speed column {names[special["speed_column"]]} has '
                           'negative values; give the speed magnitude')
        profile = (np.arange(w.size) / fs, w)
        if speed is None:
            speed = float(np.mean(w))
    prov = meta.get('provenance', '')
    prov = {str(k): str(v) for k, v in prov.items()} if isinstance(prov, dict) \
        else {'description': str(prov)}
    prov.update({'source_file': data_path.name, 'source_sha256': _sha256(data_path),
                 'units_in_source': units})
    for key, i in special.items():
        prov[key] = names[i]
    accel_names = [names[i] for i in accel]
    axes = meta.get('channel_axes')
    if axes is not None and len(axes) == len(names) and len(names) != len(accel):
        axes = [axes[i] for i in accel]
    start = None
    if meta.get('start_time') is not None:
        start = _start_time_from_meta(meta_path, meta['start_time'])
        prov['start_time'] = _iso_utc(start)
        prov['start_time_source'] = f'{meta_path.name} start_time'
    stream = Stream(str(meta.get('sensor_id', 'uniaxial')), str(meta.get('frame_id', 'housing')),
                    accel_names, [str(a) for a in (axes or ['+z'] * len(accel_names))],
                    fs, np.asarray(x, dtype=np.float64))
    return Recording([stream], float(speed), bearing, condition,
                     float(meta.get('defect_diameter_m', 0)),
                     str(meta.get('load', '')), str(meta.get('shaft_id', 'monitored')), prov,
                     ratio_to_motor=float(meta.get('ratio_to_motor', 0.0)), tach_pulses_s=tach,
                     pulses_per_revolution=ppr, speed_profile=profile,
                     start_time_ns=start)


def detect_kind(path) -> str:
    """``cwru`` for CWRU file names, ``mfpt`` for other .mat files, else ``generic``."""
    path = Path(path)
    if path.suffix.lower() == '.mat':
        return 'cwru' if (_CWRU_RE.match(path.name) or _CWRU_NORMAL_RE.match(path.name)) \
            else 'mfpt'
    return 'generic'


def bag_name(path, kind: str = 'auto') -> str:
    """Default bag name of a recording, e.g. ``cwru_OR007_6_0`` for
    ``12k_Drive_End_OR007@6_0_130.mat``, ``cwru_48k_IR007_0`` (48 kHz drive end),
    ``cwru_fe_IR007_0`` (fan end), ``cwru_normal_0``, ``mfpt_OuterRaceFault_vload_1``."""
    path = Path(path)
    kind = detect_kind(path) if kind == 'auto' else kind
    if kind == 'cwru':
        m = _CWRU_RE.match(path.name)
        if m:
            # 12k drive end (the shipped bags) keeps the short name; the 48k and fan-end
            # records of the same fault and load say which they are
            prefix = {('12', 'Drive_End'): '', ('48', 'Drive_End'): '48k_',
                      ('12', 'Fan_End'): 'fe_'}.get(
                (m.group('fs'), m.group('end')),
                f"{m.group('fs')}k_{'fe_' if m.group('end') == 'Fan_End' else ''}")
            return f"cwru_{prefix}{m.group('fault').replace('@', '_')}_{m.group('hp')}"
        m = _CWRU_NORMAL_RE.match(path.name)
        if m:
            return f"cwru_normal_{m.group('hp')}"
    if kind == 'mfpt':
        return f'mfpt_{path.stem}'
    return path.stem


def load_recording(path, meta_path=None, kind: str = 'auto', extra_catalog=None) -> Recording:
    """Load a recording; ``kind`` is ``cwru``, ``mfpt``, ``generic`` or ``auto``;
    ``extra_catalog``: user catalog file(s) for the bearing (None: ``$BEARING_CATALOG``)."""
    path = Path(path)
    if not path.is_file():
        raise BagError(f'{path}: no such file')
    if kind == 'auto':
        kind = detect_kind(path)
    if kind == 'cwru':
        return load_cwru(path, extra_catalog)
    if kind == 'mfpt':
        return load_mfpt(path, extra_catalog)
    if kind == 'generic':
        if meta_path is None:
            raise BagError(f'{path}: a CSV/WAV recording needs a metadata YAML (--meta FILE)')
        return load_generic(path, meta_path, extra_catalog)
    raise BagError(f'unknown recording kind {kind!r}; use auto, cwru, mfpt or generic')
