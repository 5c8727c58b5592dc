"""Rig files: a test rig described as data (YAML), loaded into the chain's :class:`RigConfig`.

A rig file gives the drivetrain, the bearings (which one is monitored, its mount, its load
at each load setting), the structural path from the bearing to each sensor position, and
the sensors grouped into streams. docs/rig_file.md has the schema with every field's unit;
the shipped rigs (``seed_gearbox``, ``cwru_stand``) are in ``config/rigs/`` (installed to
``share/bearing_sim/rigs``) and are loaded by name.

Validation is strict: an unknown field (a typo) is an error, and every error names the
field by its dotted path in the file and says what is allowed (:class:`RigFileError`).
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Callable, Dict, List, Tuple

import yaml

from bearing_common.catalog import (
    DATASETS_CATALOG_PATH,
    CatalogError,
    bearing_names,
    catalog_files,
    load_bearing,
)
from bearing_common.units import rpm_to_rad_s

from ..model.config import operating_clearance_range_m
from .chain import RigConfig, StreamSpec, StructuralPath
from .errors import RigConfigError, RigFileError
from .gearbox import Gearbox
from .sensors import SENSOR_MODELS, SensorModel

__all__ = ['RigFile', 'RigBearing', 'LoadSetting', 'load_rig', 'rig_names', 'rigs_dir',
           'shipped_dir', 'shipped_names', 'shipped_listing', 'DEFAULT_RIG', 'RIG_FILE_VERSION',
           'clock_to_angle_rad']

RIG_FILE_VERSION = 1
DEFAULT_RIG = 'seed_gearbox'
#: The bearing model's load acts in -y, so its load zone centre is at -pi/2 (counter-clockwise
#: from +x).
MODEL_LOAD_ZONE_RAD = -math.pi / 2
#: ModelConfig fields a bearing's ``mount`` may set (the bearing block: housing and shaft).
MOUNT_FIELDS = ('shaft_mass_kg', 'housing_mass_kg', 'housing_stiffness_n_m',
                'housing_damping_ratio', 'defect_noise_force_n', 'operating_clearance_m')


def shipped_dir(kind: str) -> Path:
    """A folder of shipped files of ``bearing_sim`` (``'rigs'``, ``'datasets'``): ``config/<kind>``
    of the source tree when this module runs from it, else the installed
    ``share/bearing_sim/<kind>``."""
    pkg_root = Path(__file__).resolve().parents[2]
    if (pkg_root / 'package.xml').is_file() and (pkg_root / 'config' / kind).is_dir():
        return pkg_root / 'config' / kind
    from ament_index_python.packages import get_package_share_directory
    return Path(get_package_share_directory('bearing_sim')) / kind


def shipped_names(kind: str) -> List[str]:
    """Names of the shipped files of ``kind`` (the YAML file stems in :func:`shipped_dir`)."""
    return sorted(p.stem for p in shipped_dir(kind).glob('*.yaml'))


def shipped_listing(kind: str, load: Callable[[str], Any]) -> str:
    """What a tool's ``--list`` prints: a line ``<name>: <description>`` per shipped file of
    ``kind`` (``load(name).description``), then the folder they are in."""
    return '\n'.join([f'{name}: {load(name).description}' for name in shipped_names(kind)]
                     + [f'(in {shipped_dir(kind)})'])


def rigs_dir() -> Path:
    """The folder of the shipped rig files (:func:`shipped_dir`)."""
    return shipped_dir('rigs')


def rig_names() -> List[str]:
    """Names of the shipped rigs (:func:`shipped_names`)."""
    return shipped_names('rigs')


def clock_to_angle_rad(clock: float, load_zone_clock: float = 6.0) -> float:
    """Defect position on a clock face (12 = top) -> the model's angle [rad].

    The model measures angles counter-clockwise from +x with its load zone at -pi/2; the clock
    position ``load_zone_clock`` is put there, and each hour is 30 deg clockwise. With the load
    zone at 6 o'clock: 6 -> -pi/2, 3 -> 0, 12 -> -3 pi/2 (= pi/2, the top).
    """
    return MODEL_LOAD_ZONE_RAD - (float(clock) - float(load_zone_clock)) * math.pi / 6.0


@dataclass(frozen=True)
class LoadSetting:
    """One load setting of the rig: the motor speed it runs at and the monitored bearing's load."""

    name: str
    motor_speed_rpm: float
    radial_load_n: float


@dataclass(frozen=True)
class RigBearing:
    """A bearing of the rig (catalog name, shaft, whether the model simulates it, its mount)."""

    name: str
    catalog: str
    shaft: str
    monitored: bool
    mount: Tuple[Tuple[str, float], ...] = ()


@dataclass(frozen=True)
class RigFile:
    """A loaded rig file.

    Attributes
    ----------
    name, description, source : str
    config : RigConfig
        The signal chain (drivetrain, paths, streams) with ``seed`` 0 and sensor noise on.
    bearings : tuple of RigBearing
        Exactly one is ``monitored`` (simulated by the bearing model).
    loads : tuple of LoadSetting
    default_load : str
    load_zone_clock : float
        Clock position (12 = top) of the load zone centre.
    defect : dict
        Default defect of the rig: ``diameter_m``, ``depth_m``, ``width_m`` (0 = diameter),
        ``track_offset_m`` (a ball spall's distance from its rolling track).
    path_bearings : dict
        Position -> name of the bearing whose housing it is on (positions on no bearing absent).
    path_gains : dict
        Position -> {bearing name: share of that bearing's outer-ring acceleration reaching it};
        ``config`` holds the monitored bearing's (a bearing not listed: 0).
    """

    name: str
    description: str
    source: str
    config: RigConfig
    bearings: Tuple[RigBearing, ...]
    loads: Tuple[LoadSetting, ...]
    default_load: str
    load_zone_clock: float
    defect: Dict[str, float]
    path_bearings: Dict[str, str]
    path_gains: Dict[str, Dict[str, float]]

    @property
    def monitored(self) -> RigBearing:
        return next(b for b in self.bearings if b.monitored)

    def simulating(self, bearing: str) -> 'RigFile':
        """The rig with ``bearing`` (a name of :attr:`bearings`) as the one the model simulates
        (CWRU: the fan-end bearing for a fan-end fault): the paths carry that bearing's gains.

        Raises
        ------
        ValueError
            An unknown bearing (the message lists them) or one off the monitored shaft.
        """
        names = [b.name for b in self.bearings]
        if bearing not in names:
            raise ValueError(f'rig {self.name} has no bearing {bearing!r}; its bearings: '
                             f'{", ".join(names)}')
        g = self.config.gearbox
        b = self.bearings[names.index(bearing)]
        if b.shaft != g.shaft_names[g.monitored_shaft]:
            raise ValueError(f'bearing {bearing!r} sits on shaft {b.shaft!r}; only a bearing on '
                             f'the monitored shaft ({g.shaft_names[g.monitored_shaft]!r}) can be '
                             'simulated')
        paths = tuple(replace(p, bearing_gain=self.path_gains[p.name].get(bearing, 0.0))
                      for p in self.config.paths)
        return replace(self, config=replace(self.config, paths=paths),
                       bearings=tuple(replace(x, monitored=x.name == bearing)
                                      for x in self.bearings))

    def load(self, name: str = '') -> LoadSetting:
        """The load setting ``name`` ('' = the default); ValueError listing the settings."""
        name = name or self.default_load
        for s in self.loads:
            if s.name == name:
                return s
        raise ValueError(f'rig {self.name} has no load setting {name!r}; its settings: '
                         + ', '.join(repr(s.name) for s in self.loads))

    def shaft_speed_rpm(self, load: str = '') -> float:
        """Speed of the monitored shaft at a load setting [rpm]."""
        return self.load(load).motor_speed_rpm / self.config.gearbox.motor_ratio

    def mount(self) -> Dict[str, float]:
        """The monitored bearing's mount as ModelConfig keyword arguments."""
        return dict(self.monitored.mount)

    def channel_bearings(self) -> Dict[str, str]:
        """Channel name -> catalog name of the bearing whose housing the channel's sensor is on."""
        cat = {b.name: b.catalog for b in self.bearings}
        out = {}
        for s in self.config.streams:
            for ch, p in zip(s.channel_names, self.config.channel_paths(s)):
                b = self.path_bearings.get(self.config.paths[p].name)
                if b:
                    out[ch] = cat[b]
        return out


# -- reading ------------------------------------------------------------------------------------
class _Reader:
    """Typed, strict access to the YAML tree, naming each field by its dotted path."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, where: str, reason: str):
        raise RigFileError(self.source, where, reason)

    def mapping(self, v, where: str, required=(), optional=()) -> dict:
        if not isinstance(v, dict):
            self.fail(where, f'must be a mapping (key: value), got {type(v).__name__}')
        allowed = tuple(required) + tuple(optional)
        for k in v:
            if k not in allowed:
                near = difflib.get_close_matches(str(k), allowed, n=1)
                self.fail(f'{where}.{k}' if where else str(k),
                          'unknown field'
                          + (f' (did you mean {near[0]!r}?)' if near else '')
                          + f'; allowed here: {", ".join(allowed)}')
        for k in required:
            if k not in v:
                self.fail(f'{where}.{k}' if where else k, 'missing; this field is required')
        return v

    def number(self, v, where: str, lo=None, hi=None, unit: str = '', lo_open=False) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            self.fail(where, f'{v!r} is not a finite number' + (f' [{unit}]' if unit else ''))
        v = float(v)
        u = f' {unit}' if unit else ''
        if lo is not None and (v <= lo if lo_open else v < lo):
            self.fail(where,
                      f'{v:g}{u} is out of range: must be {">" if lo_open else ">="} {lo:g}{u}'
                      + (f' and <= {hi:g}{u}' if hi is not None else ''))
        if hi is not None and v > hi:
            self.fail(where, f'{v:g}{u} is out of range: must be <= {hi:g}{u}')
        return v

    def integer(self, v, where: str, lo=None, hi=None) -> int:
        if isinstance(v, bool) or not isinstance(v, int):
            self.fail(where, f'{v!r} must be an integer')
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            self.fail(where, f'{v} is out of range {lo}..{hi}')
        return v

    def text(self, v, where: str) -> str:
        if not isinstance(v, str) or not v.strip():
            self.fail(where, f'{v!r} must be a non-empty string')
        return v

    def seq(self, v, where: str, min_len: int = 0) -> list:
        if not isinstance(v, list):
            self.fail(where, f'must be a list, got {type(v).__name__}')
        if len(v) < min_len:
            self.fail(where, f'give at least {min_len} entr{"y" if min_len == 1 else "ies"}')
        return v

    def boolean(self, v, where: str) -> bool:
        if not isinstance(v, bool):
            self.fail(where, f'{v!r} must be true or false')
        return v


def resolve_rig(name_or_path: str) -> Path:
    """The file of a shipped rig name or a path to a rig file (RigFileError listing the names)."""
    s = str(name_or_path).strip()
    p = Path(s).expanduser()
    if s.endswith(('.yaml', '.yml')) or '/' in s:
        if not p.is_file():
            raise RigFileError(s, '',
                               'no such file; give a path to a rig file (YAML) or a shipped rig '
                               f'name: {", ".join(rig_names())}')
        return p
    f = rigs_dir() / f'{s}.yaml'
    if not f.is_file():
        raise RigFileError(s, '', f'unknown rig name; shipped rigs: {", ".join(rig_names())} '
                           '(or give the path to a rig file)')
    return f


def load_rig(name_or_path: str = DEFAULT_RIG, extra_catalog=None,
             check_catalog: bool = True) -> RigFile:
    """Load and validate a rig file (a shipped rig's name or a path); ``extra_catalog``: user
    catalog file(s) the bearings' catalog names may come from (as the nodes' ``catalog_file``);
    ``check_catalog`` False: the names are not looked up (a node that needs no bearing data).

    Raises
    ------
    RigFileError
        Naming the file, the field (dotted path) and the fix.
    """
    path = resolve_rig(name_or_path)
    try:
        doc = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise RigFileError(str(path), '', f'cannot read it as YAML ({exc})') from None
    return parse_rig(doc, str(path), extra_catalog, check_catalog)


def parse_rig(doc, source: str = '<rig>', extra_catalog=None,
              check_catalog: bool = True) -> RigFile:
    """A rig file's YAML tree (as loaded) -> :class:`RigFile` (RigFileError on any invalid
    field)."""
    r = _Reader(source)
    top = r.mapping(doc, '', required=('rig_file_version', 'name', 'drivetrain', 'bearings',
                                       'load', 'paths', 'streams'),
                    optional=('description', 'model_rate_hz', 'block_duration_s', 'defect',
                              'sources'))
    if top['rig_file_version'] != RIG_FILE_VERSION:
        r.fail('rig_file_version',
               f'{top["rig_file_version"]!r}: this suite reads version {RIG_FILE_VERSION}')
    name = r.text(top['name'], 'name')
    fs = r.number(top.get('model_rate_hz', 51200.0), 'model_rate_hz', 1000.0, 400000.0, 'Hz')
    block = r.number(top.get('block_duration_s', 0.1), 'block_duration_s', 0.001, 10.0, 's')

    gearbox, dt = _drivetrain(r, top['drivetrain'])
    bearings = _bearings(r, top['bearings'], gearbox, extra_catalog, check_catalog)
    loads, default_load, load_zone_clock = _loads(r, top['load'])
    monitored = next(b.name for b in bearings if b.monitored)
    paths, path_bearings, gains = _paths(r, top['paths'], fs, {b.name for b in bearings},
                                         monitored, gearbox, dt['reference_speed_rad_s'])
    paths = tuple(replace(p, bearing_gain=gains[p.name].get(monitored, 0.0)) for p in paths)
    streams = _streams(r, top['streams'], [p.name for p in paths])
    defect = _defect(r, top.get('defect', {}))

    cfg = RigConfig(model_rate_hz=fs, block_duration_s=block, streams=streams, gearbox=gearbox,
                    paths=paths, **dt)
    try:
        cfg.check()
    except RigConfigError as exc:
        r.fail(_file_field(exc.field, cfg), exc.reason)
    return RigFile(name, str(top.get('description', '')), source, cfg, bearings, loads,
                   default_load, load_zone_clock, defect, path_bearings, gains)


def _file_field(field: str, cfg: RigConfig) -> str:
    """A RigConfig error field -> the rig file's dotted path."""
    names = [p.name for p in cfg.paths]
    ids = [s.sensor_id for s in cfg.streams]
    head, _, rest = field.partition('.')
    if head == 'paths' and rest:
        pname, _, f = rest.partition('.')
        f = {'modes_hz': 'modes', 'damping': 'modes', 'participation': 'modes'}.get(f, f)
        return f'paths[{names.index(pname)}].{f}' if pname in names else field
    if head in ids:
        f = {'axes': 'channels', 'positions': 'channels',
             'axis_labels': 'channels'}.get(rest, rest)
        return f'streams[{ids.index(head)}].{f}'
    return {'shaft_1x_m_s2': 'drivetrain.shaft_1x_m_s2', 'mesh_m_s2': 'drivetrain.mesh_m_s2',
            'gearbox': 'drivetrain.stages'}.get(field, field)


def _drivetrain(r: _Reader, d) -> Tuple[Gearbox, dict]:
    w = 'drivetrain'
    d = r.mapping(d, w, required=('stages', 'monitored_shaft', 'reference_shaft_speed_rpm',
                                  'shaft_1x_m_s2'),
                  optional=('shafts', 'shaft_harmonics', 'mesh_m_s2', 'mesh_harmonics',
                            'mesh_modulation'))
    stages = []
    for i, st in enumerate(r.seq(d['stages'], f'{w}.stages')):
        st = r.seq(st, f'{w}.stages[{i}]', 2)
        if len(st) != 2:
            r.fail(f'{w}.stages[{i}]', f'{st}: give [driver teeth, driven teeth]')
        stages.append(
            tuple(r.integer(z, f'{w}.stages[{i}][{j}]', 8, 10000) for j, z in enumerate(st)))
    shafts = tuple(r.text(s, f'{w}.shafts[{i}]')
                   for i, s in enumerate(r.seq(d.get('shafts', []), f'{w}.shafts')))
    if shafts and len(shafts) != len(stages) + 1:
        r.fail(f'{w}.shafts',
               f'{list(shafts)}: give {len(stages) + 1} names (one per shaft: the motor shaft, '
               'then one per stage)')
    try:
        probe = Gearbox(tuple(stages), 0, shafts)
        m = d['monitored_shaft']
        if m not in probe.shaft_names:
            r.fail(f'{w}.monitored_shaft',
                   f'{m!r} is not one of the shafts {list(probe.shaft_names)}')
        gearbox = Gearbox(tuple(stages), probe.shaft_names.index(m), shafts)
    except RigConfigError as exc:
        r.fail(f'{w}.stages', exc.reason)
    n_sh = len(stages) + 1
    one_x = tuple(r.number(v, f'{w}.shaft_1x_m_s2[{i}]', 0.0, None, 'm/s^2')
                  for i, v in enumerate(r.seq(d['shaft_1x_m_s2'], f'{w}.shaft_1x_m_s2')))
    if len(one_x) != n_sh:
        r.fail(f'{w}.shaft_1x_m_s2', f'{list(one_x)}: give {n_sh} amplitudes (one per shaft: '
               f'{", ".join(gearbox.shaft_names)})')
    mesh = tuple(r.number(v, f'{w}.mesh_m_s2[{i}]', 0.0, None, 'm/s^2')
                 for i, v in enumerate(r.seq(d.get('mesh_m_s2', []), f'{w}.mesh_m_s2')))
    if len(mesh) != len(stages):
        r.fail(f'{w}.mesh_m_s2', f'{list(mesh)}: give {len(stages)} amplitudes (one per stage)')
    dt = dict(shaft_1x_m_s2=one_x, mesh_m_s2=mesh,
              shaft_harmonics=r.integer(d.get('shaft_harmonics', 3), f'{w}.shaft_harmonics', 0,
                                        20),
              mesh_harmonics=r.integer(d.get('mesh_harmonics', 3), f'{w}.mesh_harmonics', 0, 10),
              mesh_modulation=r.number(d.get('mesh_modulation', 0.0), f'{w}.mesh_modulation', 0.0,
                                       0.5),
              reference_speed_rad_s=rpm_to_rad_s(r.number(d['reference_shaft_speed_rpm'],
                                                          f'{w}.reference_shaft_speed_rpm', 1.0,
                                                          1e5, 'rpm')))
    return gearbox, dt


def _bearings(r: _Reader, v, gearbox: Gearbox, extra_catalog,
              check_catalog: bool = True) -> Tuple[RigBearing, ...]:
    try:
        model_names = bearing_names(extra_catalog=extra_catalog)
        all_names = bearing_names(
            extra_catalog=catalog_files(extra_catalog) + [DATASETS_CATALOG_PATH])
    except CatalogError:
        # an unreadable user catalog: its reader names it when the bearing is loaded
        check_catalog = False
    out = []
    for i, b in enumerate(r.seq(v, 'bearings', 1)):
        w = f'bearings[{i}]'
        b = r.mapping(b, w, required=('name', 'catalog', 'shaft'),
                      optional=('monitored', 'mount', 'notes'))
        cat = r.text(b['catalog'], f'{w}.catalog')
        mon = r.boolean(b.get('monitored', False), f'{w}.monitored')
        if check_catalog and cat not in (model_names if mon else all_names):
            r.fail(f'{w}.catalog', f'{cat!r} is not in the bearing catalog' + (
                ' with the fields the model needs' if mon else '') + '; known: '
                f'{", ".join(model_names if mon else all_names)} (a user catalog: the '
                'catalog_file parameter)')
        if b['shaft'] not in gearbox.shaft_names:
            r.fail(f'{w}.shaft',
                   f'{b["shaft"]!r} is not one of the shafts {list(gearbox.shaft_names)}')
        mount = r.mapping(b.get('mount', {}), f'{w}.mount', optional=MOUNT_FIELDS)
        lim = {'shaft_mass_kg': (0.0, 1e4, 'kg'), 'housing_mass_kg': (0.0, 1e4, 'kg'),
               'housing_stiffness_n_m': (0.0, 1e13, 'N/m'),
               'housing_damping_ratio': (0.0, 1.0, ''), 'defect_noise_force_n': (0.0, 1e5, 'N'),
               'operating_clearance_m': (None, None, 'm')}
        if 'operating_clearance_m' in mount and check_catalog:
            # the model's own range for this bearing's balls (checked again when it is built)
            try:
                d = load_bearing(cat, extra_catalog=extra_catalog).element_diameter_m
                lim['operating_clearance_m'] = (*operating_clearance_range_m(d), 'm')
            except CatalogError:
                pass                  # its reader names the problem when the model loads it
        closed = ('defect_noise_force_n', 'operating_clearance_m')     # may be at their bound
        mt = tuple((k, r.number(x, f'{w}.mount.{k}', lim[k][0], lim[k][1], lim[k][2],
                                lo_open=k not in closed))
                   for k, x in mount.items())
        out.append(RigBearing(r.text(b['name'], f'{w}.name'), cat, b['shaft'], mon, mt))
    names = [b.name for b in out]
    if len(set(names)) != len(names):
        r.fail('bearings', f'{names}: bearing names must be unique')
    mon = [i for i, b in enumerate(out) if b.monitored]
    if len(mon) != 1:
        r.fail('bearings',
               f'{len(mon)} bearings are monitored: mark exactly one with monitored: true (the '
               'bearing model simulates that one; the others are listed for the diagnostics)')
    if out[mon[0]].shaft != gearbox.shaft_names[gearbox.monitored_shaft]:
        r.fail(f'bearings[{mon[0]}].shaft',
               f'{out[mon[0]].shaft!r}: the monitored bearing must sit on '
               f'drivetrain.monitored_shaft ({gearbox.shaft_names[gearbox.monitored_shaft]!r})')
    return tuple(out)


def _loads(r: _Reader, v) -> Tuple[Tuple[LoadSetting, ...], str, float]:
    d = r.mapping(v, 'load', required=('settings',),
                  optional=('default', 'load_zone_clock', 'notes'))
    out = []
    for i, s in enumerate(r.seq(d['settings'], 'load.settings', 1)):
        w = f'load.settings[{i}]'
        s = r.mapping(s, w, required=('name', 'motor_speed_rpm', 'radial_load_n'),
                      optional=('notes',))
        out.append(LoadSetting(str(r.text(str(s['name']), f'{w}.name')),
                               r.number(s['motor_speed_rpm'], f'{w}.motor_speed_rpm', 0.0, 6000.0,
                                        'rpm'),
                               r.number(s['radial_load_n'], f'{w}.radial_load_n', 0.0, 1e5, 'N')))
    names = [s.name for s in out]
    if len(set(names)) != len(names):
        r.fail('load.settings', f'{names}: setting names must be unique')
    default = str(d.get('default', names[0]))
    if default not in names:
        r.fail('load.default', f'{default!r} is not one of the settings {names}')
    clock = r.number(d.get('load_zone_clock', 6.0), 'load.load_zone_clock', 0.0, 12.0, "o'clock")
    return tuple(out), default, clock


#: Fields of a ``paths[].orders`` entry.
ORDER_FIELDS = ('order', 'amplitude_m_s2', 'speed_exponent', 'shaft', 'notes')
#: Default ``speed_exponent`` of an order line: the drivetrain lines' and the structure-borne
#: noise's ``(w / w_ref)**2`` (a displacement-like excitation seen as acceleration).
ORDER_SPEED_EXPONENT = 2.0


def _orders(r: _Reader, v, w: str, fs: float, gearbox: Gearbox,
            reference_speed_rad_s: float) -> tuple:
    """A path's ``orders`` -> ((order of the monitored shaft, rms [m/s^2], exponent), ...)."""
    shaft_orders = gearbox.shaft_orders()
    monitored = gearbox.shaft_names[gearbox.monitored_shaft]
    out = []
    for j, o in enumerate(r.seq(v, f'{w}.orders')):
        wo = f'{w}.orders[{j}]'
        o = r.mapping(o, wo, required=('order', 'amplitude_m_s2'),
                      optional=ORDER_FIELDS[2:])
        order = r.number(o['order'], f'{wo}.order', 0.0, 1000.0, 'x shaft speed', lo_open=True)
        amp = r.number(o['amplitude_m_s2'], f'{wo}.amplitude_m_s2', 0.0, 100.0, 'm/s^2')
        e = r.number(o.get('speed_exponent', ORDER_SPEED_EXPONENT), f'{wo}.speed_exponent', 0.0,
                     6.0)
        shaft = o.get('shaft', monitored)
        if shaft not in shaft_orders:
            r.fail(f'{wo}.shaft', f'{shaft!r} is not one of the shafts {list(shaft_orders)}')
        order_m = order * shaft_orders[shaft]
        hz = order_m * reference_speed_rad_s / (2 * math.pi)
        if hz >= 0.5 * fs:
            r.fail(f'{wo}.order',
                   f'{order:g} x the {shaft} shaft is {hz:g} Hz at the reference speed, above '
                   f'model_rate_hz/2 = {0.5 * fs:g} Hz: give a lower order (or a higher model '
                   'rate)')
        out.append((order_m, amp, e))
    return tuple(out)


def _paths(r: _Reader, v, fs: float, bearing_names, monitored: str, gearbox: Gearbox,
           reference_speed_rad_s: float,
           ) -> Tuple[Tuple[StructuralPath, ...], Dict[str, str], dict]:
    out, on, gains = [], {}, {}
    for i, p in enumerate(r.seq(v, 'paths', 1)):
        w = f'paths[{i}]'
        p = r.mapping(p, w, required=('name', 'modes'), optional=(
            'bearing', 'bearing_gains', 'bearing_gain', 'drivetrain_gain', 'structural_noise_m_s2',
            'structural_noise_highpass_hz', 'noise_modes', 'lines', 'orders', 'notes'))
        hz, zeta, part = _modes(r, p['modes'], f'{w}.modes', fs)
        noise_modes = (tuple(zip(*_modes(r, p['noise_modes'], f'{w}.noise_modes', fs)))
                       if 'noise_modes' in p else None)
        name = r.text(p['name'], f'{w}.name')
        if 'bearing' in p:
            if p['bearing'] not in bearing_names:
                r.fail(f'{w}.bearing',
                       f'{p["bearing"]!r} is not one of the bearings {sorted(bearing_names)}')
            on[name] = p['bearing']
        if 'bearing_gain' in p and 'bearing_gains' in p:
            r.fail(f'{w}.bearing_gain',
                   'give bearing_gains (per bearing) or bearing_gain (the monitored bearing\'s), '
                   'not both')
        if 'bearing_gain' in p:
            gains[name] = {monitored: r.number(p['bearing_gain'], f'{w}.bearing_gain', 0.0, 1e3)}
        else:
            bg = r.mapping(p.get('bearing_gains', {}), f'{w}.bearing_gains',
                           optional=tuple(sorted(bearing_names)))
            gains[name] = {
                b: r.number(g, f'{w}.bearing_gains.{b}', 0.0, 1e3) for b, g in bg.items()}
        lines = []
        for j, ln in enumerate(r.seq(p.get('lines', []), f'{w}.lines')):
            wl = f'{w}.lines[{j}]'
            ln = r.mapping(ln, wl, required=('frequency_hz', 'amplitude_m_s2'),
                           optional=('stream_rate_hz', 'notes'))
            lines.append((r.number(ln['frequency_hz'], f'{wl}.frequency_hz', 0.0, 0.5 * fs, 'Hz',
                                   lo_open=True),
                          r.number(ln['amplitude_m_s2'], f'{wl}.amplitude_m_s2', 0.0, 100.0,
                                   'm/s^2'),
                          r.number(ln.get('stream_rate_hz', 0.0), f'{wl}.stream_rate_hz', 0.0, 1e7,
                                   'Hz')))
        out.append(StructuralPath(
            name, tuple(hz), tuple(zeta), tuple(part), 0.0,
            r.number(p.get('drivetrain_gain', 1.0), f'{w}.drivetrain_gain', 0.0, 1e3),
            r.number(p.get('structural_noise_m_s2', 0.0), f'{w}.structural_noise_m_s2', 0.0, 100.0,
                     'm/s^2'),
            tuple(lines),
            _orders(r, p.get('orders', []), w, fs, gearbox, reference_speed_rad_s),
            r.number(p.get('structural_noise_highpass_hz', 0.0),
                     f'{w}.structural_noise_highpass_hz', 0.0, 0.5 * fs, 'Hz'),
            noise_modes))
    return tuple(out), on, gains


def _modes(r: _Reader, v, where: str, fs: float):
    """A list of ``{frequency_hz, damping_ratio, participation}`` -> (frequencies [Hz], damping
    ratios, participations), each checked; participations sum to <= 1."""
    hz, zeta, part = [], [], []
    for j, m in enumerate(r.seq(v, where)):
        wm = f'{where}[{j}]'
        m = r.mapping(m, wm, required=('frequency_hz', 'damping_ratio', 'participation'))
        hz.append(r.number(m['frequency_hz'], f'{wm}.frequency_hz', 0.0, 0.5 * fs, 'Hz',
                           lo_open=True))
        zeta.append(r.number(m['damping_ratio'], f'{wm}.damping_ratio', 0.0, 1.0, lo_open=True))
        part.append(r.number(m['participation'], f'{wm}.participation', 0.0, 1.0))
    if sum(part) > 1:
        r.fail(where, f'participations {part} sum to {sum(part):g}: they are shares of the '
               'effective mass, sum <= 1')
    return hz, zeta, part


_SENSOR_FIELDS = ('name', 'sensitivity_v_per_m_s2', 'range_m_s2', 'resonance_hz',
                  'resonance_damping',
                  'highpass_hz', 'noise_rms_m_s2', 'noise_band_hz', 'cross_axis', 'notes')


def _sensor_model(r: _Reader, v, w: str, range_m_s2) -> SensorModel:
    if isinstance(v, str):
        if v not in SENSOR_MODELS:
            r.fail(w,
                   f'{v!r} is not one of {", ".join(sorted(SENSOR_MODELS))}; or give the model '
                   f'inline (fields: {", ".join(_SENSOR_FIELDS)})')
        model = SENSOR_MODELS[v]
    else:
        d = r.mapping(v, w, required=_SENSOR_FIELDS[:-1], optional=('notes',))
        band = r.seq(d['noise_band_hz'], f'{w}.noise_band_hz', 2)
        if len(band) != 2:
            r.fail(f'{w}.noise_band_hz', f'{band}: give [low, high] in Hz')
        lo, hi = (r.number(b, f'{w}.noise_band_hz[{i}]', 0.0, None, 'Hz')
                  for i, b in enumerate(band))
        if not hi > lo:
            r.fail(f'{w}.noise_band_hz', f'{band}: high must be above low')
        model = SensorModel(
            r.text(d['name'], f'{w}.name'),
            r.number(d['sensitivity_v_per_m_s2'], f'{w}.sensitivity_v_per_m_s2', 0.0, None,
                     'V/(m/s^2)', True),
            r.number(d['range_m_s2'], f'{w}.range_m_s2', 0.0, None, 'm/s^2', True),
            r.number(d['resonance_hz'], f'{w}.resonance_hz', 0.0, None, 'Hz', True),
            r.number(d['resonance_damping'], f'{w}.resonance_damping', 0.0, 1.0, '', True),
            r.number(d['highpass_hz'], f'{w}.highpass_hz', 0.0, None, 'Hz', True),
            r.number(d['noise_rms_m_s2'], f'{w}.noise_rms_m_s2', 0.0, None, 'm/s^2'),
            (lo, hi), r.number(d['cross_axis'], f'{w}.cross_axis', 0.0, 1.0),
            str(d.get('notes', '')))
    if range_m_s2 is not None:
        model = replace(model, range_m_s2=range_m_s2)
    return model


def _streams(r: _Reader, v, path_names) -> Tuple[StreamSpec, ...]:
    out = []
    for i, s in enumerate(r.seq(v, 'streams', 1)):
        w = f'streams[{i}]'
        s = r.mapping(s, w,
                      required=('sensor_id', 'sensor_model', 'rate_hz', 'frame_id', 'channels'),
                      optional=('range_m_s2', 'sensitivity_error', 'notes'))
        rng = (r.number(s['range_m_s2'], f'{w}.range_m_s2', 0.0, None, 'm/s^2', True)
               if 'range_m_s2' in s
               else None)
        model = s['sensor_model'] if isinstance(s['sensor_model'], str) and rng is None else \
            _sensor_model(r, s['sensor_model'], f'{w}.sensor_model', rng)
        if isinstance(model, str) and model not in SENSOR_MODELS:
            _sensor_model(r, model, f'{w}.sensor_model', None)
        names, axes, pos, labels = [], [], [], []
        for j, c in enumerate(r.seq(s['channels'], f'{w}.channels', 1)):
            wc = f'{w}.channels[{j}]'
            c = r.mapping(c, wc, required=('name', 'position', 'axis'), optional=('axis_label',))
            names.append(r.text(c['name'], f'{wc}.name'))
            if c['position'] not in path_names:
                r.fail(f'{wc}.position',
                       f'{c["position"]!r} is not one of the paths {list(path_names)}')
            pos.append(c['position'])
            ax = r.seq(c['axis'], f'{wc}.axis', 3)
            ax = tuple(r.number(a, f'{wc}.axis[{k}]') for k, a in enumerate(ax))
            if len(ax) != 3 or math.hypot(*ax) < 1e-9:
                r.fail(f'{wc}.axis',
                       f'{list(ax)}: give a non-zero [x, y, z] direction in the housing frame '
                       '(x horizontal, y vertical up, z axial)')
            axes.append(ax)
            labels.append(str(c['axis_label']) if 'axis_label' in c else None)
        if len(set(names)) != len(names):
            r.fail(f'{w}.channels', f'channel names {names} must be unique within the stream')
        if any(lab is not None for lab in labels):
            if any(lab is None for lab in labels):
                r.fail(f'{w}.channels',
                       'give axis_label on every channel of the stream or on none')
        sid = r.text(s['sensor_id'], f'{w}.sensor_id')
        single = all(p == path_names[0] for p in pos)
        out.append(StreamSpec(sid,
                              r.number(s['rate_hz'], f'{w}.rate_hz', 0.0, 400000.0, 'Hz', True),
                              model,
                              tuple(names), tuple(axes), r.text(s['frame_id'], f'{w}.frame_id'),
                              r.number(s.get('sensitivity_error', 0.0), f'{w}.sensitivity_error',
                                       -0.5, 0.5),
                              () if single else tuple(pos),
                              tuple(labels) if labels[0] is not None else ()))
    ids = [s.sensor_id for s in out]
    if len(set(ids)) != len(ids):
        r.fail('streams', f'sensor ids {ids} must be unique (each is one topic accel/<sensor_id>)')
    return tuple(out)


def _defect(r: _Reader, v) -> Dict[str, float]:
    d = r.mapping(v, 'defect', optional=('diameter_m', 'depth_m', 'width_m', 'track_offset_m',
                                         'notes'))
    return {'diameter_m': r.number(d.get('diameter_m', 2.0e-3), 'defect.diameter_m', 0.0, 0.05,
                                   'm', True),
            'depth_m': r.number(d.get('depth_m', 0.2e-3), 'defect.depth_m', 0.0, 0.01, 'm', True),
            'width_m': r.number(d.get('width_m', 0.0), 'defect.width_m', 0.0, 0.05, 'm'),
            'track_offset_m': r.number(d.get('track_offset_m', 0.0), 'defect.track_offset_m', 0.0,
                                       0.02, 'm')}

