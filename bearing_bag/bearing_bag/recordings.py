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

import hashlib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np
import yaml

from bearing_common.catalog import CatalogError, load_bearing
from bearing_common.units import STANDARD_GRAVITY_M_S2, g_to_m_s2, rpm_to_rad_s  # noqa: F401 (re-exported)

from .errors import BagError

INCH_M = 0.0254
LBF_N = 4.4482216152605
HP_W = 745.69987158227

CONDITIONS = ('healthy', 'outer_race', 'inner_race', 'ball')   # = BearingHealth.CONDITION_*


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

    def custom_data(self) -> Dict[str, str]:
        """String map for metadata.yaml ``custom_data`` and the MCAP ``bearing_rig`` record."""
        d = {'bearing': self.bearing, 'condition': self.condition,
             'fault_label': self.provenance.get('fault_label', self.condition),
             'defect_diameter_m': repr(float(self.defect_diameter_m)), 'load': self.load,
             'shaft_speed_rad_s': repr(float(self.shaft_speed_rad_s)),
             'shaft_speed_rpm': repr(round(self.shaft_speed_rad_s * 60 / (2 * math.pi), 6)),
             'shaft_id': self.shaft_id}
        for s in self.streams:
            d[f'sample_rate_hz.{s.sensor_id}'] = repr(float(s.sample_rate_hz))
            d[f'channels.{s.sensor_id}'] = ','.join(s.channel_names)
        d.update({f'provenance.{k}': str(v) for k, v in self.provenance.items()})
        return d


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


def _check_bearing(path: Path, name: str) -> None:
    try:
        load_bearing(name)
    except CatalogError as exc:
        raise BagError(f'{path}: {exc}') from None


def _loadmat(path: Path) -> dict:
    from scipy.io import loadmat
    try:
        return loadmat(str(path), squeeze_me=True, struct_as_record=False)
    except (OSError, ValueError, NotImplementedError, TypeError) as exc:
        raise BagError(f'{path}: cannot read as a MATLAB .mat file ({exc})') from None


_CWRU_RE = re.compile(r'^(?P<fs>\d+)k_(?P<end>Drive_End|Fan_End)_(?P<fault>(?P<kind>OR|IR|B)'
                      r'(?P<size>\d{3})(?:@(?P<clock>\d+))?)_(?P<hp>\d)_(?P<rec>\d+)\.mat$')
_CWRU_NORMAL_RE = re.compile(r'^normal_(?P<hp>\d)_(?P<rec>\d+)\.mat$')
_CWRU_KIND = {'OR': 'outer_race', 'IR': 'inner_race', 'B': 'ball'}


def load_cwru(path) -> Recording:
    """A CWRU Bearing Data Center ``.mat`` file as a :class:`Recording`.

    File names ``<fs>k_<Drive|Fan>_End_<fault>_<HP>_<record>.mat`` (e.g.
    ``12k_Drive_End_OR007@6_0_130.mat``) or ``normal_<HP>_<record>.mat`` (48 kHz).
    Variables ``X<rec>_DE_time``, ``X<rec>_FE_time``, ``X<rec>_BA_time`` [g] become the
    channels ``drive_end``, ``fan_end``, ``base`` of stream ``uniaxial``; ``X<rec>RPM``
    is the motor (= drive-end bearing shaft) speed. Bearing: SKF_6205_2RS (drive end).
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
    if 'drive_end' not in names:
        raise BagError(f'{path}: no variable X{rec:03d}_DE_time; not a CWRU drive-end record')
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
            'note': 'fan_end channel sits on the fan-end bearing (SKF 6203), not the catalog '
                    'bearing'}
    stream = Stream('uniaxial', 'housing', names, ['+z'] * len(names), fs, data)
    return Recording([stream], rpm_to_rad_s(rpm), 'SKF_6205_2RS', condition, size,
                     f'{int(g["hp"])} hp', 'motor', prov, ratio_to_motor=1.0)


_MFPT_KIND = (('OuterRace', 'outer_race'), ('InnerRace', 'inner_race'), ('baseline', 'healthy'),
              ('Baseline', 'healthy'))


def load_mfpt(path) -> Recording:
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
    stream = Stream('uniaxial', 'housing', ['radial'], ['+z'], fs, g_to_m_s2(x[None, :]))
    return Recording([stream], 2 * math.pi * shaft_hz, 'MFPT_NICE', condition, 0.0,
                     f'{load_lbf:g} lbf', 'monitored', prov)


def load_generic(data_path, meta_path) -> Recording:
    """A CSV or WAV recording described by a small YAML file, as a :class:`Recording`.

    YAML keys: ``bearing`` (catalog name), ``condition`` (healthy/outer_race/inner_race/
    ball), ``shaft_speed_rpm`` or ``shaft_hz``, ``units`` (``g`` or ``m/s^2``, default g),
    ``sample_rate_hz`` (CSV: required; WAV: checked against the file), ``scale`` (units
    per count, WAV integer data; default 1), optional ``channel_names``, ``sensor_id``
    (default ``uniaxial``), ``load``, ``defect_diameter_m``, ``provenance`` (text or map).
    CSV: one column per channel, optional header row of channel names, ``,`` or ``;``.
    """
    data_path, meta_path = Path(data_path), Path(meta_path)
    try:
        meta = yaml.safe_load(meta_path.read_text(encoding='utf-8')) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise BagError(f'{meta_path}: cannot read the metadata YAML ({exc})') from None
    if not isinstance(meta, dict):
        raise BagError(f'{meta_path}: must be a YAML map of keys (bearing, condition, ...)')

    def need(key):
        if key not in meta:
            raise BagError(f'{meta_path}: missing key {key!r}; see docs/bags.md for the keys')
        return meta[key]

    bearing = str(need('bearing'))
    _check_bearing(meta_path, bearing)
    condition = str(need('condition'))
    if condition not in CONDITIONS:
        raise BagError(f'{meta_path}: condition {condition!r} is not one of '
                       f'{", ".join(CONDITIONS)}')
    if 'shaft_speed_rpm' in meta:
        speed = rpm_to_rad_s(float(meta['shaft_speed_rpm']))
    elif 'shaft_hz' in meta:
        speed = 2 * math.pi * float(meta['shaft_hz'])
    else:
        raise BagError(f'{meta_path}: give the shaft speed as shaft_speed_rpm or shaft_hz')
    if not (math.isfinite(speed) and speed > 0):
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
        elif suffix in ('.csv', '.txt'):
            if fs_meta is None:
                raise BagError(f'{meta_path}: missing key \'sample_rate_hz\' (required for CSV)')
            fs = float(fs_meta)
            text = data_path.read_text(encoding='utf-8')
            delim = ';' if text.count(';') > text.count(',') else ','
            first = text.splitlines()[0] if text else ''
            skip = 0
            try:
                [float(v) for v in first.split(delim)]
            except ValueError:
                header = [v.strip() for v in first.split(delim)]
                skip = 1
            arr = np.loadtxt(data_path, delimiter=delim, skiprows=skip, ndmin=2)
        else:
            raise BagError(f'{data_path}: unsupported file type {suffix!r}; use .csv or .wav')
    except (OSError, ValueError) as exc:
        raise BagError(f'{data_path}: cannot read ({exc})') from None
    if arr.ndim == 1:
        arr = arr[:, None]
    x = arr.T * scale
    names = meta.get('channel_names') or header or [f'ch{i}' for i in range(x.shape[0])]
    if len(names) != x.shape[0]:
        raise BagError(f'{meta_path}: {len(names)} channel_names for {x.shape[0]} data columns')
    for i, name in enumerate(names):
        _check_finite(data_path, str(name), x[i])
    if units == 'g':
        x = g_to_m_s2(x)
    prov = meta.get('provenance', '')
    prov = {str(k): str(v) for k, v in prov.items()} if isinstance(prov, dict) \
        else {'description': str(prov)}
    prov.update({'source_file': data_path.name, 'source_sha256': _sha256(data_path),
                 'units_in_source': units})
    stream = Stream(str(meta.get('sensor_id', 'uniaxial')), str(meta.get('frame_id', 'housing')),
                    [str(n) for n in names], [str(a) for a in meta.get('channel_axes',
                                                                      ['+z'] * len(names))],
                    fs, np.asarray(x, dtype=np.float64))
    return Recording([stream], speed, bearing, condition, float(meta.get('defect_diameter_m', 0)),
                     str(meta.get('load', '')), str(meta.get('shaft_id', 'monitored')), prov,
                     ratio_to_motor=float(meta.get('ratio_to_motor', 0.0)))


def detect_kind(path) -> str:
    """``cwru`` for CWRU file names, ``mfpt`` for other .mat files, else ``generic``."""
    path = Path(path)
    if path.suffix.lower() == '.mat':
        return 'cwru' if (_CWRU_RE.match(path.name) or _CWRU_NORMAL_RE.match(path.name)) \
            else 'mfpt'
    return 'generic'


def bag_name(path, kind: str = 'auto') -> str:
    """Default bag name of a recording, e.g. ``cwru_OR007_6_0`` for
    ``12k_Drive_End_OR007@6_0_130.mat``, ``cwru_normal_0``, ``mfpt_OuterRaceFault_vload_1``."""
    path = Path(path)
    kind = detect_kind(path) if kind == 'auto' else kind
    if kind == 'cwru':
        m = _CWRU_RE.match(path.name)
        if m:
            return f"cwru_{m.group('fault').replace('@', '_')}_{m.group('hp')}"
        m = _CWRU_NORMAL_RE.match(path.name)
        if m:
            return f"cwru_normal_{m.group('hp')}"
    if kind == 'mfpt':
        return f'mfpt_{path.stem}'
    return path.stem


def load_recording(path, meta_path=None, kind: str = 'auto') -> Recording:
    """Load a recording; ``kind`` is ``cwru``, ``mfpt``, ``generic`` or ``auto``."""
    path = Path(path)
    if not path.is_file():
        raise BagError(f'{path}: no such file')
    if kind == 'auto':
        kind = detect_kind(path)
    if kind == 'cwru':
        return load_cwru(path)
    if kind == 'mfpt':
        return load_mfpt(path)
    if kind == 'generic':
        if meta_path is None:
            raise BagError(f'{path}: a CSV/WAV recording needs a metadata YAML (--meta FILE)')
        return load_generic(path, meta_path)
    raise BagError(f'unknown recording kind {kind!r}; use auto, cwru, mfpt or generic')
