"""The parameters of the rig's nodes as data: name, default, description (with unit), range.

No ROS imports; the tables are of :class:`bearing_common.node.Param` and the nodes declare
them with :func:`declare_rig_parameters` (the rig file's values as the defaults; the parameters
given explicitly, :func:`overridden`, override its fields). One table per node, so
the defaults exist once (a test holds them against ``config/rig.yaml`` and docs/rig.md).
``gear_teeth`` is one entry shared by both nodes: the rig's gearbox.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable, Iterable, List, Optional, Sequence, Tuple

from bearing_common.catalog import CONDITIONS, bearing_names
from bearing_common.errors import ParameterError
from bearing_common.node import Param, declare_all
from bearing_common.units import rad_s_to_rpm, rpm_to_rad_s

from .rig.chain import RigConfig, StructuralPath, default_streams
from .rig.errors import RigConfigError, RigFileError
from .rig.gearbox import Gearbox
from .rig.profiles import preset_names
from .rig.rig_file import DEFAULT_RIG, RigFile, load_rig, rig_names
from .rig.sensors import SENSOR_MODELS

__all__ = ['GEAR_TEETH', 'RIG', 'LOAD', 'SIMULATION', 'SPEED_PROFILE', 'rig_config',
           'rig_defaults', 'speed_profile_defaults', 'rig_parameters', 'parameter_of',
           'RIG_CHOICE', 'overridden', 'declare_rig_parameters']

PROFILES = ('constant', 'ramp', 'steps', 'file')
RPM_MAX = 6000.0


#: The rig's gearbox, read by both nodes (speed_profile: the first stage maps motor to shaft;
#: simulation: shaft orders and gear meshes). config/rig.yaml gives it once for both.
GEAR_TEETH = Param('gear_teeth', list(Gearbox().teeth),
                   'the rig gearbox: teeth z1 (input pinion), z2 (intermediate gear), z3 '
                   '(intermediate pinion), z4 (output gear); motor/shaft = z2/z1. speed_profile '
                   'and simulation must have the same (config/rig.yaml sets both)')

#: The rig file both nodes start from (a shipped rig's name or a path; docs/rig_file.md) and its
#: load setting. Parameters given on the command line or in a params file override its fields.
RIG = Param('rig', DEFAULT_RIG,
            'rig file: a shipped rig (' + ', '.join(rig_names()) + ') or the path to a rig '
            'file (docs/rig_file.md); parameters given explicitly override its fields')
LOAD = Param('load', '',
             "load setting of the rig file (its motor speed and radial load; e.g. '2 hp' on "
             "cwru_stand); empty = the rig's default")

SPEED_PROFILE = (
    RIG,
    LOAD,
    Param('profile', 'constant', 'motor profile: ' + ', '.join(PROFILES), choices=PROFILES),
    Param('preset', '',
          'name of a bundled profile (overrides profile): ' + ', '.join(preset_names())),
    Param('motor_speed_rpm', 1500.0, 'constant profile: drive motor speed [rpm]', 0.0, RPM_MAX),
    Param('ramp_start_rpm', 600.0, 'ramp: start motor speed [rpm]', 0.0, RPM_MAX),
    Param('ramp_end_rpm', 1000.0, 'ramp: end motor speed [rpm]', 0.0, RPM_MAX),
    Param('ramp_duration_s', 9.6, 'ramp: duration [s]', 1e-3, 1e6),
    Param('ramp_delay_s', 0.0, 'ramp: hold at the start speed first [s]', 0.0, 1e6),
    Param('steps_rpm', [250.0, 500.0, 1000.0, 1500.0],
          'steps: motor speeds [rpm], each held step_duration_s'),
    Param('step_duration_s', 10.0, 'steps: time per step [s]', 1e-3, 1e6),
    Param('step_transition_s', 1.0, 'steps: linear speed change at the start of each step [s]',
          1e-3, 1e5),
    Param('profile_file', '',
          'file profile: YAML (motor_rpm: [[t_s, rpm], ...]) or CSV (time_s,motor_rpm)'),
    GEAR_TEETH,
    Param('publish_rate_hz', 50.0, 'shaft_state rate [Hz]', 1.0, 5000.0),
    Param('tachometer_rate_hz', 20.0, 'tachometer message rate [Hz] (pulses are exact times)', 0.1,
          5000.0),
    Param('pulses_per_revolution', 1, 'tachometer pulses per shaft revolution', 1, 4096),
    Param('shaft_id', 'intermediate', 'shaft_id written in the messages'),
    Param('wait_for_subscribers', 1,
          'start the profile (time 0) only once shaft_state has this many '
          'subscribers, so its consumers get it from the start; 0 = start at once', 0, 1000),
)

SIMULATION = (
    RIG,
    LOAD,
    Param('bearing', 'ER16K',
          'catalog name of the monitored bearing: ' + ', '.join(bearing_names())
          + ', or an entry of catalog_file'),
    Param('catalog_file', '',
          'user catalog YAML that adds or overrides bearing entries (the model needs the model '
          'fields as well as the kinematic ones; docs/diagnostics.md); empty = $BEARING_CATALOG'),
    Param('condition', 'healthy', 'health state: ' + ', '.join(CONDITIONS), read_only=False,
          choices=CONDITIONS),
    Param('defect_diameter_m', 2.0e-3, 'spall length along the rolling direction [m]', 1e-6, 0.05,
          False),
    Param('defect_depth_m', 0.2e-3, 'spall depth [m]', 1e-6, 0.01, False),
    Param('defect_width_m', 0.0, 'spall width across the raceway [m]; 0 = diameter', 0.0, 0.05,
          False),
    Param('defect_angle_rad', -math.pi / 2,
          'spall position, counter-clockwise from +x [rad]; -pi/2 = load '
          'zone (races)', -2 * math.pi, 2 * math.pi, False),
    Param('defect_track_offset_m', 0.0,
          'ball spall only: distance on the ball from its rolling track [m]; a spall clear of '
          'the race contacts strikes nothing (docs/model.md, Defects)', 0.0, 0.02, False),
    Param('radial_load_n', 500.0, 'radial load on the shaft, acting in -y [N]', 0.0, 1e5),
    Param('cage_slip', 0.01,
          'reduced model: cage speed = (1 - cage_slip) x kinematic cage speed (real '
          'bearings slip 1-2 %, so fault lines sit that much below the kinematic value)', 0.0,
          0.2),
    Param('model_mode', 'multibody',
          "bearing model: 'multibody' (the seed's Newton-Euler model, cage slip from the "
          "dynamics; 4-7x real time through the rig with the fast integrator) or 'reduced' "
          "(massless balls, imposed cage_slip; ~2.5x faster through the rig)",
          choices=('reduced', 'multibody')),
    Param('integrator', 'fast',
          "multibody model's integrator: 'fast' (6.5 us steps, stiff ball contact linearly "
          "implicit, within the accuracy goals on the damaged cases wherever the reference is "
          "converged) or 'reference' (the original 2.44 us explicit steps, 2.6x the CPU); "
          "docs/model.md, Fast integrator", choices=('fast', 'reference')),
    Param('model_rate_hz', 51200.0,
          'internal rate of the model and signal chain [Hz]; every stream rate '
          'must divide it', 1000.0, 400000.0),
    Param('triaxial_rate_hz', 25600.0, 'triaxial stream sample rate [Hz]', 100.0, 400000.0),
    Param('uniaxial_rate_hz', 51200.0, 'uniaxial stream sample rate [Hz]', 100.0, 400000.0),
    Param('block_duration_s', 0.1, 'duration of one published block [s]', 0.001, 10.0),
    Param('fast_clock', False,
          'own /clock and run as fast as the model computes (refused when another node publishes '
          '/clock)'),
    Param('duration_s', 0.0, 'stop streaming after this much stream time [s]; 0 = never', 0.0,
          1e9),
    Param('start_after_subscribers', 0,
          'start the stream (fast_clock: the /clock) only once every accel '
          'topic has this many subscribers, so a batch run or test loses no block', 0, 1000),
    Param('shaft_state_timeout_s', 0.5, 'shaft_state older than this is stale [s]', 0.01, 60.0),
    Param('seed', 0, 'seed of every random generator (noise, phases, ball spacing)', 0,
          2 ** 31 - 1),
    GEAR_TEETH,
    Param('shaft_1x_m_s2', [0.2, 0.3, 0.15],
          '1x line of the input, intermediate, output shafts at the '
          'reference speed [m/s^2 peak]; harmonic h has 1/h of it'),
    Param('shaft_harmonics', 3, 'harmonics per shaft', 0, 20),
    Param('mesh_m_s2', [2.0, 1.2],
          'first gear-mesh harmonic of stage 1, 2 at the reference speed [m/s^2 peak]'),
    Param('mesh_harmonics', 3, 'harmonics per gear mesh', 0, 10),
    Param('mesh_modulation', 0.2, 'amplitude modulation depth of each mesh by each of its shafts',
          0.0, 0.5),
    Param('reference_shaft_speed_rpm', 600.0,
          'intermediate shaft speed at which the drivetrain amplitudes '
          'are given [rpm]; they scale with (speed/reference)^2', 1.0, 1e5),
    Param('housing_modes_hz', [5600.0, 9300.0],
          "structural modes of the gearbox casing [Hz] (the bearing "
          "block's own support mode is in the model)"),
    Param('housing_damping_ratios', [0.03, 0.02], 'damping ratio of each casing mode'),
    Param('housing_participation', [0.25, 0.1],
          'effective-mass share of each casing mode (sum <= 1)'),
    Param('structural_noise_m_s2', 0.3,
          'broadband structure-borne noise at the reference speed [m/s^2 rms]', 0.0, 100.0),
    Param('sensor_noise', True, 'add the electrical noise of the accelerometers'),
    Param('triaxial_sensor_model', 'PCB_356A17', 'triaxial accelerometer model',
          choices=tuple(SENSOR_MODELS)),
    Param('uniaxial_sensor_model', 'IMI_608A11', 'uniaxial accelerometer model',
          choices=tuple(SENSOR_MODELS)),
    Param('triaxial_sensitivity_error', 0.0, 'real/nominal sensitivity - 1 of the triaxial', -0.5,
          0.5),
    Param('uniaxial_sensitivity_error', 0.0, 'real/nominal sensitivity - 1 of the uniaxials', -0.5,
          0.5),
    Param('uniaxial_angles_rad', [math.pi / 2, 0.0], 'radial mounting angle of each uniaxial, '
          'counter-clockwise from +x [rad] (pi/2 = vertical)'),
)


#: RigConfig fields -> simulation parameter, where the names differ (else '.' -> '_':
# : 'triaxial.rate_hz' -> 'triaxial_rate_hz'). The
# housing_* parameters are the first structural path's.
PARAMETER_OF_FIELD = {'gearbox': 'gear_teeth',
                      'reference_speed_rad_s': 'reference_shaft_speed_rpm',
                      'uniaxial.axes': 'uniaxial_angles_rad'}
_PATH_PARAMETERS = {'modes_hz': 'housing_modes_hz', 'damping': 'housing_damping_ratios',
                    'participation': 'housing_participation',
                    'structural_noise_m_s2': 'structural_noise_m_s2'}
#: RigConfig fields that are simulation parameters as they are (tuples where marked).
_RIG_FIELDS = {'model_rate_hz': False, 'block_duration_s': False, 'shaft_1x_m_s2': True,
               'shaft_harmonics': False,
               'mesh_m_s2': True, 'mesh_harmonics': False, 'mesh_modulation': False,
               'sensor_noise': False, 'seed': False}


def parameter_of(field: str) -> str:
    """The simulation parameter a :class:`~bearing_sim.rig.errors.RigConfigError` field comes
    from."""
    head, _, rest = field.partition('.')
    if head == 'paths' and rest:
        return _PATH_PARAMETERS.get(rest.partition('.')[2], field)
    return PARAMETER_OF_FIELD.get(field, field.replace('.', '_'))


def rig_config(p: dict, rig: Optional[RigFile] = None, given: Iterable[str] = ()) -> RigConfig:
    """The rig configuration of the simulation's parameter values ``p`` (``{name: value}``).

    ``rig`` None: every parameter counts (the seed's layout: a triaxial and a uniaxial stream,
    one structural path). Else the rig file's configuration, with only the parameters named in
    ``given`` (those set on the command line or in a params file) applied over its fields;
    ``seed`` and ``sensor_noise`` are run settings and always apply.

    Raises
    ------
    RigConfigError
        From the gearbox (``gear_teeth``); a stream parameter for a stream the rig does not
        have (``'<sensor_id>.rate_hz'``); the others are raised by ``RigConfig.check``.
        :func:`parameter_of` names the parameter of its field.
    """
    if rig is None:
        tri, uni = default_streams(p['triaxial_rate_hz'], p['uniaxial_rate_hz'],
                                   p['uniaxial_angles_rad'])
        streams = tuple(dataclasses.replace(s, sensor_model=p[f'{s.sensor_id}_sensor_model'],
                                            sensitivity_error=p[
                                                f'{s.sensor_id}_sensitivity_error'])
                        for s in (tri, uni))
        fields = {f: tuple(p[parameter_of(f)]) if seq else p[parameter_of(f)] for f,
                  seq in _RIG_FIELDS.items()}
        path = StructuralPath('housing', tuple(p['housing_modes_hz']),
                              tuple(p['housing_damping_ratios']),
                              tuple(p['housing_participation']),
                              structural_noise_m_s2=p['structural_noise_m_s2'])
        return RigConfig(streams=streams, gearbox=Gearbox.from_teeth(p['gear_teeth']),
                         paths=(path,),
                         reference_speed_rad_s=rpm_to_rad_s(p['reference_shaft_speed_rpm']),
                         **fields)
    given = set(given)
    cfg = dataclasses.replace(rig.config, seed=p['seed'], sensor_noise=p['sensor_noise'])
    change = {f: (tuple(p[parameter_of(f)]) if seq else p[parameter_of(f)]) for f,
              seq in _RIG_FIELDS.items()
              if parameter_of(f) in given}
    if 'gear_teeth' in given:
        change['gearbox'] = Gearbox.from_teeth(p['gear_teeth'])
    if 'reference_shaft_speed_rpm' in given:
        change['reference_speed_rad_s'] = rpm_to_rad_s(p['reference_shaft_speed_rpm'])
    path = {f: (tuple(p[n]) if f != 'structural_noise_m_s2' else p[n]) for f,
            n in _PATH_PARAMETERS.items()
            if n in given}
    if path:
        change['paths'] = (dataclasses.replace(cfg.paths[0], **path),) + tuple(cfg.paths[1:])
    streams = {s.sensor_id: s for s in cfg.streams}
    for name in sorted(given):
        sid, _, what = name.partition('_')
        if (what not in ('rate_hz', 'sensor_model', 'sensitivity_error', 'angles_rad')
                or sid not in ('triaxial', 'uniaxial')):
            continue
        if sid not in streams:
            raise RigConfigError(f'{sid}.{what}' if what != 'angles_rad' else f'{sid}.axes',
                                 f'rig {rig.name} has no stream {sid!r}; its streams: '
                                 f'{", ".join(streams)}')
        s = streams[sid]
        if what == 'angles_rad':
            axes = default_streams(uniaxial_angles_rad=p[name])[1].axes
            if len(axes) != len(s.axes):
                raise RigConfigError(f'{sid}.axes',
                                     f'{list(p[name])}: give one angle per channel of the rig\'s '
                                     f'{sid} stream ({", ".join(s.channel_names)})')
            streams[sid] = dataclasses.replace(s, axes=axes)
        else:
            streams[sid] = dataclasses.replace(s, **{what: p[name]})
    change['streams'] = tuple(streams.values())
    return dataclasses.replace(cfg, **change)


def _stream_defaults(rig: RigFile) -> dict:
    out = {}
    for s in rig.config.streams:
        if s.sensor_id not in ('triaxial', 'uniaxial'):
            continue
        out[f'{s.sensor_id}_rate_hz'] = float(s.rate_hz)
        out[f'{s.sensor_id}_sensitivity_error'] = float(s.sensitivity_error)
        if isinstance(s.sensor_model, str):
            out[f'{s.sensor_id}_sensor_model'] = s.sensor_model
        if s.sensor_id == 'uniaxial' and all(abs(a[2]) < 1e-12 for a in s.axes):
            out['uniaxial_angles_rad'] = [math.atan2(a[1], a[0]) for a in s.axes]
    return out


def rig_defaults(rig: RigFile, load: str = '') -> dict:
    """The simulation's parameter defaults the rig file gives (``declare_all`` defaults): its
    values where a parameter can hold them (an empty list cannot: ``gear_teeth`` and ``mesh_m_s2``
    of a direct drive keep the table's, unused unless given).

    Raises
    ------
    ValueError
        ``load`` is not one of the rig's settings (the message lists them).
    """
    cfg, setting, path = rig.config, rig.load(load), rig.config.paths[0]
    d = {'bearing': rig.monitored.catalog, 'radial_load_n': setting.radial_load_n,
         'model_rate_hz': cfg.model_rate_hz, 'block_duration_s': cfg.block_duration_s,
         'defect_diameter_m': rig.defect['diameter_m'], 'defect_depth_m': rig.defect['depth_m'],
         'defect_width_m': rig.defect['width_m'],
         'defect_track_offset_m': rig.defect['track_offset_m'],
         'shaft_1x_m_s2': list(cfg.shaft_1x_m_s2),
         'shaft_harmonics': cfg.shaft_harmonics, 'mesh_harmonics': cfg.mesh_harmonics,
         'mesh_modulation': cfg.mesh_modulation,
         'reference_shaft_speed_rpm': rad_s_to_rpm(cfg.reference_speed_rad_s),
         'structural_noise_m_s2': path.structural_noise_m_s2}
    if cfg.gearbox.teeth:
        d['gear_teeth'] = list(cfg.gearbox.teeth)
        d['mesh_m_s2'] = list(cfg.mesh_m_s2)
    if path.modes_hz:
        d.update(housing_modes_hz=list(path.modes_hz), housing_damping_ratios=list(path.damping),
                 housing_participation=list(path.participation))
    d.update(_stream_defaults(rig))
    return d


def speed_profile_defaults(rig: RigFile, load: str = '') -> dict:
    """speed_profile's parameter defaults the rig file gives: the load setting's motor speed, the
    monitored shaft's name, the gearbox (see :func:`rig_defaults`)."""
    g = rig.config.gearbox
    d = {'motor_speed_rpm': rig.load(load).motor_speed_rpm,
         'shaft_id': g.shaft_names[g.monitored_shaft]}
    if g.teeth:
        d['gear_teeth'] = list(g.teeth)
    return d


def rig_parameters(rig: str, load: str, defaults_of, **load_kw) -> Tuple[RigFile, dict]:
    """The rig file a node's ``rig`` parameter names and the defaults ``defaults_of(rig_file,
    load)`` gives its other parameters (:func:`rig_defaults`, :func:`speed_profile_defaults`).

    Raises
    ------
    ValueError
        ``'parameter rig: ...'`` (the rig file's error) or ``'parameter load: ...'``.
    """
    try:
        rig_file = load_rig(rig, **load_kw)
    except RigFileError as exc:
        raise ValueError(f'parameter rig: {exc}') from None
    try:
        return rig_file, defaults_of(rig_file, load)
    except ValueError as exc:
        raise ValueError(f'parameter load: {exc}') from None


#: The parameters that choose the rig file and its setting: not overrides of its fields.
RIG_CHOICE = ('rig', 'load')


def overridden(overrides: Iterable[str], declared: Iterable[str]) -> List[str]:
    """The parameters given explicitly that override the rig file's fields, sorted.

    Parameters
    ----------
    overrides : iterable of str
        The names given on the command line or in a params file.
    declared : iterable of str
        The names the node declares (a given name it does not declare is an error elsewhere).
    """
    return sorted(set(overrides) & set(declared) - set(RIG_CHOICE))


def declare_rig_parameters(node, table: Sequence[Param], defaults_of: Callable,
                           catalog: bool = True) -> Tuple[RigFile, dict, List[str]]:
    """Declare a rig node's parameter table, the rig file's values as the defaults.

    ``rig`` and ``load`` (and ``catalog_file``) are declared first; the rig file they name
    gives the defaults of the others (``defaults_of(rig_file, load)``: :func:`rig_defaults`,
    :func:`speed_profile_defaults`).

    Parameters
    ----------
    node : rclpy.node.Node
    table : sequence of Param
        The node's parameters.
    catalog : bool
        Whether the rig file's bearings are looked up, in the shipped catalog and the node's
        ``catalog_file``; False for a node that needs no bearing data.

    Returns
    -------
    (rig_file, values, given)
        The rig file, ``{name: value}`` of every parameter, and :func:`overridden`.

    Raises
    ------
    ParameterError
        ``parameter rig: ...``, ``parameter load: ...``, or a refused value (``declare_all``).
    """
    head = [q for q in table if q.name in RIG_CHOICE + (('catalog_file',) if catalog else ())]
    p = declare_all(node, head)
    kw = {'extra_catalog': p['catalog_file'] or None} if catalog else {'check_catalog': False}
    try:
        rig, defaults = rig_parameters(p['rig'], p['load'], defaults_of, **kw)
    except ValueError as exc:
        raise ParameterError(str(exc)) from None
    p.update(declare_all(node, [q for q in table if q not in head], defaults))
    return rig, p, overridden(node._parameter_overrides, p)
