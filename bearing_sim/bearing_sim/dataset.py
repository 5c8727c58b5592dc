"""Labelled simulated data sets: a matrix file expands into cases, each case one bag (no DDS).

The library of ``simulate_dataset``:

* :func:`load_matrix` reads and validates a matrix file (YAML, docs/datasets.md) before anything
  runs: unknown fields, rigs, conditions and load settings, and defect sizes that do not fit the
  rig's bearing are a :class:`MatrixError` naming the field and the fix;
* :func:`expand` makes the cases: the cartesian product of conditions x defect sizes x clock
  positions x loads (or motor speeds) x seeds, with the exclusions that follow from the physics
  (no size for a healthy bearing, a clock position for the outer race only: the inner race and
  the balls turn);
* :func:`run_case` simulates one case with :func:`bearing_sim.record.simulate_recording` and
  writes its bag atomically (into ``DIR/.partial/<case id>`` first, renamed into place when
  complete, so an interrupted case leaves no bag that looks complete);
* :func:`run_dataset` runs the cases not yet done on local processes or a Dask cluster, the
  same engines as ``bearing_diag.batch.run_batch``, and writes ``manifest.csv``.

Determinism: a case's seed comes from the matrix's ``seed_base`` and the case's labels
(:func:`case_seed`), never from the order or the worker it runs on, and the bag writer stamps
the messages with the record's own time, so the same matrix gives byte-identical bags.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import itertools
import json
import math
import os
import shutil
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import yaml

from bearing_bag.convert import recording_to_bag
from bearing_common.catalog import CONDITIONS, load_bearing
from bearing_common.units import INCH_M

from .model.config import max_track_offset_m
from .record import RecordSettings, fault_label, simulate_recording
from .rig.errors import RigFileError
from .rig.rig_file import load_rig, shipped_dir, shipped_names

__all__ = ['MatrixError', 'Matrix', 'Case', 'CaseResult', 'load_matrix', 'parse_matrix', 'expand',
           'case_seed', 'randomisation', 'randomised_rig', 'bag_sha256', 'run_case',
           'run_dataset', 'write_manifest', 'read_manifest', 'MANIFEST_COLUMNS', 'datasets_dir',
           'dataset_names']

MATRIX_VERSION = 1
_TOP_FIELDS = {
    'dataset_version': 'schema version (1)',
    'name': 'name of the data set',
    'description': 'free text',
    'rig': 'shipped rig name or rig file path',
    'conditions': 'list of healthy, inner_race, outer_race, ball',
    'defect_sizes_in': 'defect diameters [in] for the faulty conditions',
    'defect_sizes_m': 'defect diameters [m] for the faulty conditions',
    'defect_depth_m': 'defect depth [m] (default the rig file\'s)',
    'defect_clocks': 'outer-race clock positions (12 = top)',
    'defect_track_offsets_m': 'ball spalls\' distances from the rolling track [m] (default the '
                              'rig file\'s)',
    'loads': "load settings of the rig (e.g. '0 hp')",
    'motor_speeds_rpm': 'constant motor speeds [rpm] overriding the load setting\'s',
    'duration_s': 'recorded duration per case [s]',
    'settle_s': 'simulated first and dropped [s]',
    'seeds': 'records per case, each with its own seed',
    'seed_base': 'integer mixed into every case seed',
    'model_mode': 'multibody or reduced',
    'integrator': 'fast or reference',
    'rate_hz': 'sample rate of every stream [Hz]',
    'sensor_noise': 'true/false',
    'block_duration_s': 'duration of one AccelerometerBlock message [s]',
    'catalog_file': 'user bearing catalog YAML',
    'randomise': 'domain randomisation per case: noise_floor_db [lo, hi], path_gain_db '
                 '[lo, hi], resonance_jitter r (docs/datasets.md)',
    'notes': 'free text',
}
#: The fields of ``randomise`` and their allowed magnitude: (kind, limit).
_RANDOMISE = {
    'noise_floor_db': ('range', 40.0),   # structural noise of every path [dB re the rig file]
    'path_gain_db': ('range', 40.0),     # the bearing's gain into every path [dB re the rig file]
    'resonance_jitter': ('fraction', 0.5),  # every path mode's frequency x (1 + U(-r, r))
}
MANIFEST_COLUMNS = ('case_id', 'file', 'sha256', 'rig', 'rig_sha256', 'fault_label', 'condition',
                    'defect_diameter_m', 'defect_size_in', 'defect_depth_m', 'defect_clock',
                    'defect_track_offset_m', 'defect_meets_races',
                    'load', 'motor_speed_rpm',
                    'shaft_speed_rpm', 'radial_load_n', 'seed_index', 'seed', 'duration_s',
                    'settle_s',
                    'model_mode', 'integrator', 'rate_hz', 'sensor_noise', 'block_duration_s',
                    'noise_floor_db', 'path_gain_db', 'resonance_scale')


class MatrixError(ValueError):
    """A matrix file that cannot be run; the message names the field and the fix."""


@dataclass(frozen=True)
class Matrix:
    """A validated matrix file (SI units; sizes in metres)."""

    name: str
    source: str
    rig: str
    conditions: Tuple[str, ...]
    defect_sizes_m: Tuple[float, ...]
    defect_depth_m: Optional[float]
    defect_clocks: Tuple[Optional[float], ...]
    loads: Tuple[str, ...]
    motor_speeds_rpm: Tuple[Optional[float], ...]
    duration_s: float
    settle_s: float
    seeds: int
    seed_base: int
    model_mode: str
    integrator: str
    rate_hz: Optional[float]
    sensor_noise: bool
    block_duration_s: float
    catalog_file: str
    description: str = ''
    rig_sha256: str = ''
    #: ``defect_track_offsets_m``: (None,) = the rig file's
    defect_track_offsets_m: Tuple[Optional[float], ...] = (None,)
    #: ``randomise``: (field, value) pairs; ranges as (lo, hi), the jitter as a number.
    randomise: Tuple[Tuple[str, object], ...] = ()


@dataclass(frozen=True)
class Case:
    """One record of the data set: every label and setting of its bag."""

    case_id: str
    rig: str
    condition: str
    defect_diameter_m: float          # 0 for healthy
    defect_depth_m: Optional[float]
    defect_clock: Optional[float]     # outer race only
    load: str
    motor_speed_rpm: Optional[float]  # None = the load setting's
    seed_index: int
    seed: int
    duration_s: float
    settle_s: float
    model_mode: str
    integrator: str
    rate_hz: Optional[float]
    sensor_noise: bool
    block_duration_s: float
    catalog_file: str = ''
    rig_sha256: str = ''              # of the rig file: a changed rig is a changed case
    noise_floor_db: float = 0.0       # domain randomisation (the matrix's ``randomise``):
    path_gain_db: float = 0.0         # structural noise and bearing gain of every path [dB],
    resonance_scale: float = 1.0      # factor on every path mode's frequency [-]
    defect_track_offset_m: Optional[float] = None   # ball only; None = the rig file's

    @property
    def simulated_s(self) -> float:
        """Simulated time of the case [s] (settling included)."""
        return self.duration_s + self.settle_s


@dataclass
class CaseResult:
    """A finished case: its manifest row, or ``error`` naming what failed."""

    case_id: str
    row: Dict[str, str] = field(default_factory=dict)
    wall_s: float = 0.0
    skipped: bool = False
    error: str = ''


# ---------------------------------------------------------------- matrix files

def datasets_dir() -> Path:
    """The shipped matrices (:func:`~bearing_sim.rig.rig_file.shipped_dir`)."""
    return shipped_dir('datasets')


def dataset_names() -> List[str]:
    """Names of the shipped matrices (file stems in :func:`datasets_dir`)."""
    return shipped_names('datasets')


def load_matrix(name_or_path) -> Matrix:
    """Read and validate a matrix file (a path, or a shipped matrix's name)."""
    p = Path(name_or_path)
    if not p.is_file() and not p.suffix:
        shipped = datasets_dir() / f'{p.name}.yaml'
        if shipped.is_file():
            p = shipped
    if not p.is_file():
        raise MatrixError(
            f'{name_or_path}: no such matrix file (shipped: {", ".join(dataset_names())})')
    try:
        doc = yaml.safe_load(p.read_text(encoding='utf-8'))
    except yaml.YAMLError as exc:
        raise MatrixError(f'{p}: not valid YAML ({exc})') from None
    return parse_matrix(doc, str(p))


def _num_list(src, key, doc, positive=True) -> Tuple[float, ...]:
    v = doc[key]
    v = v if isinstance(v, list) else [v]
    out = []
    for x in v:
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) or \
                (positive and x <= 0):
            raise MatrixError(f'{src}: {key}: {x!r} is not a number{" > 0" if positive else ""}; '
                              'give a list of numbers, e.g. [0.007, 0.014]')
        out.append(float(x))
    if not out:
        raise MatrixError(f'{src}: {key} is an empty list; give at least one value or leave the '
                          'field out')
    return tuple(out)


def _number(src, key, doc, default, lo=0.0, lo_open=True):
    v = doc.get(key, default)
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or \
            (v <= lo if lo_open else v < lo):
        raise MatrixError(
            f'{src}: {key}: {v!r} must be a number {">" if lo_open else ">="} {lo:g}')
    return float(v)


def _condition_axis(src: str, doc: dict, key: str, conds, condition: str, only: str,
                    lo: float, hi: float, outside: str) -> Tuple[Optional[float], ...]:
    """The values of a matrix axis that only ``condition`` has (``(None,)`` when not given):
    a list of numbers in ``[lo, hi]``; else a :class:`MatrixError` saying it is for ``only``,
    or that a value ``outside`` the range."""
    if key not in doc:
        return (None,)
    if condition not in conds:
        raise MatrixError(f'{src}: {key} is for {only}; add {condition} to conditions or drop '
                          f'{key}')
    values = _num_list(src, key, doc, positive=False)
    off = [v for v in values if not lo <= v <= hi]
    if off:
        raise MatrixError(f'{src}: {key}: {off[0]:g} {outside}')
    return values


def _randomise(src, spec) -> Tuple[Tuple[str, object], ...]:
    if spec is None:
        return ()
    if not isinstance(spec, dict):
        raise MatrixError(f'{src}: randomise: give a mapping of ' + ', '.join(_RANDOMISE))
    unknown = sorted(set(spec) - set(_RANDOMISE))
    if unknown:
        raise MatrixError(f'{src}: randomise: unknown field(s) {", ".join(unknown)}; the fields '
                          'are ' + ', '.join(_RANDOMISE))
    out = []
    for key in _RANDOMISE:
        if key not in spec:
            continue
        kind, limit = _RANDOMISE[key]
        v = spec[key]
        if kind == 'range':
            ok = (isinstance(v, list) and len(v) == 2
                  and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                          and math.isfinite(x) and abs(x) <= limit for x in v) and v[0] <= v[1])
            if not ok:
                raise MatrixError(f'{src}: randomise.{key}: {v!r}: give [low, high] in dB, low '
                                  f'<= high, each within +-{limit:g}')
            out.append((key, (float(v[0]), float(v[1]))))
        else:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 <= v < limit:
                raise MatrixError(f'{src}: randomise.{key}: {v!r}: give a fraction in '
                                  f'[0, {limit:g}), e.g. 0.1 for +-10 %')
            out.append((key, float(v)))
    return tuple(out)


def parse_matrix(doc, source: str = '<matrix>') -> Matrix:
    """Validate a parsed matrix document against its rig (:func:`load_matrix` without the file)."""
    src = source
    if not isinstance(doc, dict):
        raise MatrixError(
            f'{src}: a matrix file is a mapping of fields ({", ".join(_TOP_FIELDS)})')
    unknown = sorted(set(doc) - set(_TOP_FIELDS))
    if unknown:
        raise MatrixError(f'{src}: unknown field(s) {", ".join(unknown)}; the fields are: '
                          + '; '.join(f'{k} ({v})' for k, v in _TOP_FIELDS.items()))
    if doc.get('dataset_version', MATRIX_VERSION) != MATRIX_VERSION:
        raise MatrixError(f'{src}: dataset_version {doc.get("dataset_version")!r}: this '
                          f'simulate_dataset reads version {MATRIX_VERSION}')
    for req in ('rig', 'conditions'):
        if req not in doc:
            raise MatrixError(f'{src}: the field {req} is missing ({_TOP_FIELDS[req]})')
    catalog_file = str(doc.get('catalog_file') or '')
    if catalog_file and not Path(catalog_file).is_absolute():
        catalog_file = str((Path(source).parent / catalog_file).resolve())
    rig_name = str(doc['rig'])
    rig_ref = rig_name
    if rig_name.endswith(('.yaml', '.yml')) and not Path(rig_name).is_absolute():
        rig_ref = str((Path(source).parent / rig_name).resolve())
    try:
        rig = load_rig(rig_ref, extra_catalog=catalog_file or None)
    except RigFileError as exc:
        raise MatrixError(f'{src}: rig {rig_name!r}: {exc}') from None
    conds = doc['conditions'] if isinstance(doc['conditions'], list) else [doc['conditions']]
    bad = [c for c in conds if c not in CONDITIONS]
    if bad or not conds:
        raise MatrixError(f'{src}: conditions: {", ".join(map(repr, bad)) or "empty"}: give a '
                          'list of '
                          + ', '.join(CONDITIONS))
    if len(set(conds)) != len(conds):
        raise MatrixError(f'{src}: conditions: {conds} lists a condition twice')
    faulty = [c for c in conds if c != 'healthy']
    if 'defect_sizes_in' in doc and 'defect_sizes_m' in doc:
        raise MatrixError(f'{src}: give defect_sizes_in or defect_sizes_m, not both')
    if 'defect_sizes_in' in doc:
        sizes = tuple(s * INCH_M for s in _num_list(src, 'defect_sizes_in', doc))
        size_key = 'defect_sizes_in'
    elif 'defect_sizes_m' in doc:
        sizes = _num_list(src, 'defect_sizes_m', doc)
        size_key = 'defect_sizes_m'
    else:
        sizes, size_key = (float(rig.defect['diameter_m']),), 'the rig file\'s defect.diameter_m'
    if faulty:
        b = load_bearing(rig.monitored.catalog, extra_catalog=catalog_file or None)
        too_big = [s for s in sizes if s >= b.element_diameter_m]
        if too_big:
            raise MatrixError(f'{src}: {size_key}: {too_big[0] / INCH_M:.4g} in '
                              f'({too_big[0]:.4g} m) is not smaller than the ball of {b.name} '
                              f'({b.element_diameter_m / INCH_M:.4g} in, '
                              f'{b.element_diameter_m:.4g} m); give sizes below the ball '
                              'diameter')
    elif size_key != 'the rig file\'s defect.diameter_m' or 'defect_clocks' in doc:
        raise MatrixError(f'{src}: defect sizes or clocks are given but conditions is only '
                          'healthy; add inner_race, outer_race or ball, or drop the defect '
                          'fields')
    clocks = _condition_axis(src, doc, 'defect_clocks', conds, 'outer_race',
                             'the outer race only (the inner race and the balls turn, so their '
                             'defect has no fixed position)', 0.0, 12.0,
                             'is not a clock position 0..12 (12 = top)')
    pole = (max_track_offset_m(load_bearing(rig.monitored.catalog,
                                            extra_catalog=catalog_file or None))
            if 'ball' in conds else math.inf)
    offsets = _condition_axis(src, doc, 'defect_track_offsets_m', conds, 'ball',
                              'ball spalls only (a race spall lies on its raceway)', 0.0, pole,
                              f'm is not a distance 0..{pole:.4g} m on the ball (a quarter of '
                              'its circumference)')
    loads = doc.get('loads', [rig.default_load])
    loads = [str(x) for x in (loads if isinstance(loads, list) else [loads])]
    names = [s.name for s in rig.loads]
    bad = [x for x in loads if x not in names]
    if bad or not loads:
        raise MatrixError(f'{src}: loads: {", ".join(map(repr, bad)) or "empty"}: rig {rig.name} '
                          f'has the load settings {", ".join(map(repr, names))}')
    speeds = _num_list(src, 'motor_speeds_rpm', doc) if 'motor_speeds_rpm' in doc else (None,)
    seeds = doc.get('seeds', 1)
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise MatrixError(f'{src}: seeds: {seeds!r}: give the number of records per case (an '
                          'integer >= 1)')
    seed_base = doc.get('seed_base', 0)
    if isinstance(seed_base, bool) or not isinstance(seed_base, int):
        raise MatrixError(f'{src}: seed_base: {seed_base!r}: give an integer')
    mode = doc.get('model_mode', 'multibody')
    if mode not in ('multibody', 'reduced'):
        raise MatrixError(
            f'{src}: model_mode: {mode!r}: give multibody or reduced (docs/model.md)')
    integ = doc.get('integrator', 'fast')
    if integ not in ('fast', 'reference'):
        raise MatrixError(f'{src}: integrator: {integ!r}: give fast or reference')
    noise = doc.get('sensor_noise', True)
    if not isinstance(noise, bool):
        raise MatrixError(f'{src}: sensor_noise: {noise!r}: give true or false')
    duration = _number(src, 'duration_s', doc, 10.0)
    settle = _number(src, 'settle_s', doc, 0.5, lo_open=False)
    block = _number(src, 'block_duration_s', doc, 0.1)
    if block > 10:
        raise MatrixError(f'{src}: block_duration_s: {block:g} must be in (0, 10] s')
    rate = _number(src, 'rate_hz', doc, None)
    depth = _number(src, 'defect_depth_m', doc, None)
    randomise = _randomise(src, doc.get('randomise'))
    return Matrix(name=str(doc.get('name') or Path(source).stem), source=source, rig=rig_ref,
                  conditions=tuple(conds), defect_sizes_m=sizes, defect_depth_m=depth,
                  defect_clocks=clocks, defect_track_offsets_m=offsets,
                  loads=tuple(loads), motor_speeds_rpm=speeds, duration_s=duration,
                  settle_s=settle,
                  seeds=seeds, seed_base=seed_base, model_mode=mode, integrator=integ,
                  rate_hz=rate,
                  sensor_noise=noise, block_duration_s=block, catalog_file=catalog_file,
                  description=str(doc.get('description') or ''), randomise=randomise,
                  rig_sha256=hashlib.sha256(Path(rig.source).read_bytes()).hexdigest())


# ---------------------------------------------------------------- cases

def _label(condition: str, size_m: float, clock: Optional[float]) -> str:
    return fault_label(condition, size_m, clock)


def case_seed(seed_base: int, key: str) -> int:
    """Seed of a case: the first 31 bits of sha256(``seed_base:key``), ``key`` the case id.

    Independent of the case's position in the matrix and of the worker that runs it, and
    different for every case, so no two records share a noise realisation.
    """
    return int(hashlib.sha256(f'{int(seed_base)}:{key}'.encode()).hexdigest()[:8], 16) & 0x7FFFFFFF


def randomisation(spec: Sequence[Tuple[str, object]], seed: int) -> Dict[str, float]:
    """A case's draw of the matrix's ``randomise`` (uniform; dB uniform in dB), from its seed.

    Returns
    -------
    dict
        ``noise_floor_db``, ``path_gain_db`` [dB] and ``resonance_scale`` [-] for the fields
        ``spec`` gives (the others keep the rig file's values: 0 dB, factor 1).
    """
    import random
    rng = random.Random(int(seed))
    out: Dict[str, float] = {}
    for key, v in spec:
        if key == 'resonance_jitter':
            out['resonance_scale'] = round(1.0 + rng.uniform(-v, v), 6)
        else:
            out[key] = round(rng.uniform(*v), 3)
    return out


def randomised_rig(rig, c: 'Case'):
    """``rig`` with a case's domain randomisation applied to every structural path: structural
    noise x ``10**(noise_floor_db / 20)``, bearing gain x ``10**(path_gain_db / 20)``, every
    mode's frequency (the noise's own modes too) x ``resonance_scale``. The rig itself when
    nothing is randomised."""
    if c.noise_floor_db == 0.0 and c.path_gain_db == 0.0 and c.resonance_scale == 1.0:
        return rig
    gn, gb = 10.0 ** (c.noise_floor_db / 20.0), 10.0 ** (c.path_gain_db / 20.0)
    k = c.resonance_scale
    paths = tuple(dataclasses.replace(
        p, structural_noise_m_s2=p.structural_noise_m_s2 * gn, bearing_gain=p.bearing_gain * gb,
        modes_hz=tuple(f * k for f in p.modes_hz),
        noise_modes=(None if p.noise_modes is None
                     else tuple((f * k, z, q) for f, z, q in p.noise_modes)))
        for p in rig.config.paths)
    return dataclasses.replace(rig, config=dataclasses.replace(rig.config, paths=paths))


def _safe(text: str) -> str:
    return ''.join(c if c.isalnum() or c in '@.-' else '' for c in text.replace(' ', ''))


def expand(m: Matrix) -> List[Case]:
    """The cases of a matrix, in a fixed order (conditions, sizes, clocks, loads, speeds, seeds).

    Exclusions: a healthy bearing has no size and no clock position; only the outer race has a
    clock position (the inner race and the balls turn). Case ids are the fault label, the load,
    the speed when given and the seed index, e.g. ``OR014@6_2hp_s1``: unique, and stable when the
    matrix grows, so a resumed run finds the cases it already has.
    """
    cases = []
    for cond in m.conditions:
        sizes = (0.0,) if cond == 'healthy' else m.defect_sizes_m
        clocks = m.defect_clocks if cond == 'outer_race' else (None,)
        offsets = m.defect_track_offsets_m if cond == 'ball' else (None,)
        for size, clock, offset, load, rpm, k in itertools.product(
                sizes, clocks, offsets, m.loads, m.motor_speeds_rpm, range(m.seeds)):
            label = _label(cond, size, clock)
            track = f't{offset * 1e3:g}mm' if offset is not None else ''
            cid = '_'.join(
                x for x in (_safe(label), track, _safe(load), f'{rpm:g}rpm' if rpm else '',
                            f's{k}') if x)
            draw = randomisation(m.randomise, case_seed(m.seed_base, cid + ':randomise'))
            cases.append(Case(case_id=cid, rig=m.rig, condition=cond, defect_diameter_m=size,
                              defect_depth_m=m.defect_depth_m if cond != 'healthy' else None,
                              defect_clock=clock, load=load, motor_speed_rpm=rpm, seed_index=k,
                              seed=case_seed(m.seed_base, cid), duration_s=m.duration_s,
                              settle_s=m.settle_s,
                              model_mode=m.model_mode, integrator=m.integrator, rate_hz=m.rate_hz,
                              sensor_noise=m.sensor_noise, block_duration_s=m.block_duration_s,
                              catalog_file=m.catalog_file, rig_sha256=m.rig_sha256,
                              defect_track_offset_m=offset, **draw))
    ids = [c.case_id for c in cases]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    if dup:
        raise MatrixError(f'{m.source}: cases {dup[:3]} occur twice (a size or speed listed '
                          'twice?); list each value once')
    return cases


# ---------------------------------------------------------------- one case

def bag_sha256(bag_dir) -> str:
    """sha256 of a bag folder: of every file's relative path, a NUL and its bytes, in sorted
    order."""
    h = hashlib.sha256()
    root = Path(bag_dir)
    for p in sorted(q for q in root.rglob('*') if q.is_file()):
        h.update(p.relative_to(root).as_posix().encode() + b'\0')
        with open(p, 'rb') as fh:
            for chunk in iter(lambda: fh.read(1 << 20), b''):
                h.update(chunk)
    return h.hexdigest()


def _settings_key(c: Case) -> Dict[str, object]:
    return {k: v for k, v in dataclasses.asdict(c).items()}


def _sidecar(out_dir: Path, case_id: str) -> Path:
    return out_dir / '.cases' / f'{case_id}.json'


def completed_row(c: Case, out_dir) -> Optional[Dict[str, str]]:
    """The manifest row of a case already complete in ``out_dir`` (its bag and its record of the
    settings, written after the bag), else None. A bag made with other settings is an error."""
    out_dir = Path(out_dir)
    side = _sidecar(out_dir, c.case_id)
    if not (out_dir / c.case_id).is_dir() or not side.is_file():
        return None
    done = json.loads(side.read_text(encoding='utf-8'))
    if done.get('settings') != json.loads(json.dumps(_settings_key(c))):
        raise MatrixError(f'{out_dir / c.case_id} was simulated with other settings (or another '
                          'version of the rig file) than the matrix gives now; write to a new '
                          '-o DIR, or delete that folder to have it redone')
    return done['row']


def run_case(c: Case, out_dir) -> CaseResult:
    """Simulate one case and write its bag ``out_dir/<case id>`` atomically; never raises.

    The bag is written into ``out_dir/.partial/<case id>`` (same folder name, so the MCAP file
    names are the final ones) and renamed into place when complete; then its settings and
    manifest row go to ``out_dir/.cases/<case id>.json``, which marks it complete.
    """
    t0 = time.perf_counter()
    out_dir = Path(out_dir)
    try:
        row = completed_row(c, out_dir)
        if row is not None:
            return CaseResult(c.case_id, row, time.perf_counter() - t0, skipped=True)
        rig = randomised_rig(load_rig(c.rig, extra_catalog=c.catalog_file or None), c)
        s = RecordSettings(condition=c.condition,
                           defect_diameter_m=(c.defect_diameter_m if c.condition != 'healthy'
                                              else None),
                           defect_depth_m=c.defect_depth_m, defect_clock=c.defect_clock,
                           defect_track_offset_m=c.defect_track_offset_m, load=c.load,
                           duration_s=c.duration_s, settle_s=c.settle_s, seed=c.seed,
                           model_mode=c.model_mode,
                           integrator=c.integrator, motor_speed_rpm=c.motor_speed_rpm,
                           rates_hz=({st.sensor_id: c.rate_hz for st in rig.config.streams}
                                     if c.rate_hz else {}),
                           sensor_noise=c.sensor_noise, catalog_file=c.catalog_file)
        rec = simulate_recording(rig, s, rig_name=Path(c.rig).stem)
        part = out_dir / '.partial' / c.case_id
        final = out_dir / c.case_id
        if part.exists():
            shutil.rmtree(part)
        part.parent.mkdir(parents=True, exist_ok=True)
        recording_to_bag(rec, part, block_duration_s=c.block_duration_s)
        if final.exists():                      # a half-written bag of an interrupted run
            shutil.rmtree(final)
        os.replace(part, final)
        p = rec.provenance
        row = {'case_id': c.case_id, 'file': c.case_id, 'sha256': bag_sha256(final),
               'rig': p['rig'], 'rig_sha256': c.rig_sha256,
               'fault_label': p['fault_label'], 'condition': c.condition,
               'defect_diameter_m': p['defect_diameter_m'],
               'defect_size_in': (f'{c.defect_diameter_m / INCH_M:.3f}'
                                  if c.condition != 'healthy' else '0'),
               'defect_depth_m': p['defect_depth_m'], 'defect_clock': p['defect_clock'],
               'defect_track_offset_m': p['defect_track_offset_m'],
               'defect_meets_races': p['defect_meets_races'],
               'load': p['load'], 'motor_speed_rpm': p['motor_speed_rpm'],
               'shaft_speed_rpm': repr(rec.shaft_hz * 60.0),
               'radial_load_n': p['radial_load_n'], 'seed_index': str(c.seed_index),
               'seed': str(c.seed), 'duration_s': repr(c.duration_s), 'settle_s': p['settle_s'],
               'model_mode': c.model_mode, 'integrator': c.integrator,
               'rate_hz': ';'.join(f'{st.sample_rate_hz:g}' for st in rec.streams),
               'sensor_noise': str(c.sensor_noise).lower(),
               'block_duration_s': repr(c.block_duration_s),
               'noise_floor_db': repr(c.noise_floor_db), 'path_gain_db': repr(c.path_gain_db),
               'resonance_scale': repr(c.resonance_scale)}
        side = _sidecar(out_dir, c.case_id)
        side.parent.mkdir(parents=True, exist_ok=True)
        tmp = side.with_suffix('.tmp')
        tmp.write_text(json.dumps({'settings': _settings_key(c), 'row': row}, indent=1),
                       encoding='utf-8')
        os.replace(tmp, side)
        return CaseResult(c.case_id, row, time.perf_counter() - t0)
    except Exception as exc:  # noqa: BLE001 -- a failed case is reported, the others go on
        return CaseResult(c.case_id, {}, time.perf_counter() - t0,
                          error=f'{c.case_id}: {type(exc).__name__}: {exc}')


# ---------------------------------------------------------------- many cases

def write_manifest(rows: Sequence[Dict[str, str]], path) -> None:
    """``manifest.csv`` (:data:`MANIFEST_COLUMNS`), written to a temp file and renamed."""
    path = Path(path)
    tmp = path.with_suffix('.csv.tmp')
    with open(tmp, 'w', newline='', encoding='utf-8') as fh:
        w = csv.DictWriter(fh, fieldnames=MANIFEST_COLUMNS, lineterminator='\n')
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, path)


def read_manifest(path) -> List[Dict[str, str]]:
    with open(path, newline='', encoding='utf-8') as fh:
        return list(csv.DictReader(fh))


@dataclass
class Progress:
    """What the progress line shows: cases done, simulated seconds per wall second, time left."""

    total: int
    total_sim_s: float
    done: int = 0
    skipped: int = 0
    failed: int = 0
    sim_s: float = 0.0                  # simulated in this run (skipped cases not counted)
    left_sim_s: float = 0.0
    t0: float = field(default_factory=time.perf_counter)

    @property
    def sim_rate(self) -> float:
        dt = time.perf_counter() - self.t0
        return self.sim_s / dt if dt > 0 else 0.0

    @property
    def eta_s(self) -> float:
        r = self.sim_rate
        return self.left_sim_s / r if r > 0 else math.nan

    def line(self) -> str:
        eta = self.eta_s
        left = '?' if not math.isfinite(eta) else (
            f'{eta / 60:.1f} min' if eta >= 90 else f'{eta:.0f} s')
        return (f'{self.done}/{self.total} cases ({self.skipped} already there, {self.failed} '
                f'failed), {self.sim_rate:.2f} simulated s/s, {left} left')


def run_dataset(cases: Sequence[Case], out_dir, workers: Optional[int] = None,
                scheduler: Optional[str] = None,
                progress: Optional[Callable[[Progress], None]] = None,
                scheduler_timeout_s: float = 20.0) -> List[CaseResult]:
    """Run ``cases`` into ``out_dir`` (cases already complete are skipped) and write
    ``manifest.csv``.

    Parameters
    ----------
    workers : int, optional
        Local worker processes (default every core, ``os.cpu_count()``); 1 = in this process.
    scheduler : str, optional
        Address of a Dask distributed scheduler; ``out_dir`` must be the same path on the workers
        (a shared file system).
    progress : callable, optional
        Called with a :class:`Progress` after every finished case.

    Returns
    -------
    list of CaseResult, in the order of ``cases``. The manifest lists the complete cases, in
    that order; failed cases are left out of it (run again to redo them).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    todo, results = [], [None] * len(cases)
    prog = Progress(len(cases), sum(c.simulated_s for c in cases))
    for i, c in enumerate(cases):
        row = completed_row(c, out_dir)
        if row is None:
            todo.append(i)
        else:
            results[i] = CaseResult(c.case_id, row, 0.0, skipped=True)
            prog.done += 1
            prog.skipped += 1
    prog.left_sim_s = sum(cases[i].simulated_s for i in todo)
    prog.t0 = time.perf_counter()
    if progress:
        progress(prog)

    def finished(i: int, r: CaseResult):
        results[i] = r
        prog.done += 1
        prog.left_sim_s -= cases[i].simulated_s
        if r.error:
            prog.failed += 1
        else:
            prog.sim_s += cases[i].simulated_s
        if progress:
            progress(prog)

    n_local = min(workers or os.cpu_count() or 1, max(len(todo), 1))
    if scheduler and todo:
        from distributed import Client
        from distributed import as_completed as dask_completed
        with Client(scheduler, timeout=f'{scheduler_timeout_s}s') as client:
            futs = client.map(run_case, [cases[i] for i in todo], out_dir=str(out_dir.resolve()),
                              pure=False)
            index = {f.key: i for f, i in zip(futs, todo)}
            try:
                for f in dask_completed(futs):
                    finished(index[f.key], f.result())
            except BaseException:             # interrupted: no case goes
                                              # on writing after we return
                client.cancel(futs)
                raise
    elif n_local <= 1:
        for i in todo:
            finished(i, run_case(cases[i], out_dir))
    elif todo:
        ex = ProcessPoolExecutor(max_workers=n_local)
        try:
            futs = {ex.submit(run_case, cases[i], out_dir): i for i in todo}
            for f in as_completed(futs):
                finished(futs[f], f.result())
        except BaseException:                 # interrupted (Ctrl-C, SIGTERM):
                                              # stop the workers now;
            procs = list((getattr(ex, '_processes', None) or {}).values())
            ex.shutdown(wait=False, cancel_futures=True)
            for proc in procs:                # their half-written bags stay in .partial
                proc.terminate()
            for proc in procs:
                proc.join(5.0)
            raise
        ex.shutdown()
    shutil.rmtree(out_dir / '.partial', ignore_errors=True)
    write_manifest([r.row for r in results if r and not r.error], out_dir / 'manifest.csv')
    return results  # type: ignore[return-value]
