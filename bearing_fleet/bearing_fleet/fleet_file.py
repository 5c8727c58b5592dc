"""The fleet file: which rigs to run and how (YAML; no ROS imports).

Format (every key but ``rigs`` and each rig's ``namespace`` is optional)::

    domain_id: 7               # ROS_DOMAIN_ID of every node; default: the environment's
    on_failure: keep_running   # or stop_fleet: what the launcher does when a node dies
    status_period_s: 5.0       # the launcher prints the rigs' table this often; 0 = never
    stop_timeout_s: 10.0       # SIGINT, then SIGKILL after this long [s]
    monitor: true              # also start fleet_monitor (per-rig summary on /diagnostics_agg)
    bag_dir: bags              # where recorders write (<bag_dir>/<rig>_<date>-<time>)
    defaults:                  # any rig key but namespace, applied to every rig
      bearing: ER16K
    rigs:
      - namespace: rig1        # ROS name; every node of the rig runs under /rig1
        preset: seed_600rpm    # speed_profile preset, or
        # profile: constant    # speed_profile profile (its parameters under parameters:)
        condition: healthy     # healthy, outer_race, inner_race, ball
        model_mode: multibody  # multibody (the simulation's default) or reduced
        bearing: ER16K         # catalog name (simulation and diagnostic)
        fast_clock: false      # true: the rig runs on its own /<rig>/clock, as fast as it computes
        duration_s: 0.0        # stream time after which the simulation stops streaming; 0 = never
        diagnostic: true       # start the diagnostic node
        recorder: false        # true, or a mapping of recorder parameters (output, topics, ...)
        parameters:            # extra parameters per node: speed_profile, simulation, diagnostic,
        recorder
          simulation: {seed: 3}

Each rig becomes one process per node, started as ``ros2 run`` does (ament index, then
``<prefix>/lib/<pkg>/<exe>``) with ``--ros-args -r __ns:=/<rig> --params-file <file>``;
the launcher writes that parameters file (:meth:`Fleet.params_document`: fully qualified node
names). In ``fast_clock`` mode every node of the rig also gets ``-r /clock:=/<rig>/clock``, since
only one node per domain may own ``/clock`` and each rig's simulation owns one.
"""

from __future__ import annotations

import dataclasses
import os
import re
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import yaml

from bearing_common.catalog import CONDITIONS
from bearing_common.node import matched_text
from bearing_fleet.errors import FleetFileError

MODEL_MODES = ('reduced', 'multibody')
PROFILES = ('constant', 'ramp', 'steps', 'file')
ON_FAILURE = ('keep_running', 'stop_fleet')
#: node name -> (package, executable)
NODE_EXECUTABLES = {
    'speed_profile': ('bearing_sim', 'speed_profile'),
    'simulation': ('bearing_sim', 'simulation'),
    'diagnostic': ('bearing_diag', 'diagnostic'),
    'recorder': ('bearing_bag', 'recorder'),
}
#: what a rig's recorder records by default (relative names: the rig's own topics).
RECORDER_TOPICS = ('shaft_state', 'tachometer', 'accel/triaxial', 'accel/uniaxial',
                   'bearing_health', 'fault_detection')
FLEET_KEYS = ('domain_id', 'on_failure', 'status_period_s', 'stop_timeout_s', 'monitor', 'bag_dir',
              'defaults', 'rigs')
RIG_KEYS = ('namespace', 'preset', 'profile', 'condition', 'model_mode', 'bearing', 'fast_clock',
            'duration_s', 'diagnostic', 'recorder', 'parameters')
_SEGMENT = re.compile(r'[A-Za-z][A-Za-z0-9_]*')


@dataclasses.dataclass(frozen=True)
class NodeSpec:
    """One node process of a rig."""

    rig: str                  # rig namespace, e.g. '/rig1'
    node: str                 # node name: speed_profile, simulation, diagnostic, recorder
    package: str
    executable: str
    parameters: Dict[str, Any]
    remaps: Dict[str, str]
    #: (node of the same rig, text): start this node only once each text is in that node's log
    start_after: Tuple[Tuple[str, str], ...] = ()

    @property
    def fqn(self) -> str:
        """Fully qualified node name (``/rig1/simulation``)."""
        return f'{self.rig}/{self.node}'

    def ros_args(self, params_file: Optional[str] = None) -> List[str]:
        """``--ros-args`` part of the command line."""
        args = ['--ros-args'] + (['-r', f'__ns:={self.rig}'] if self.rig else [])
        for a, b in self.remaps.items():
            args += ['-r', f'{a}:={b}']
        if params_file:
            args += ['--params-file', str(params_file)]
        return args


@dataclasses.dataclass(frozen=True)
class Rig:
    """One rig of the fleet, validated, defaults applied."""

    namespace: str
    preset: str
    profile: str
    condition: str
    model_mode: str          # '' = the simulation's own default
    bearing: str
    fast_clock: bool
    duration_s: float
    diagnostic: bool
    recorder: Optional[Dict[str, Any]]       # None = no recorder, else its parameters
    parameters: Dict[str, Dict[str, Any]]

    @property
    def name(self) -> str:
        """The namespace without slashes, for file names (``/plant/rig1`` -> ``plant_rig1``)."""
        return self.namespace.strip('/').replace('/', '_')

    def nodes(self) -> List[NodeSpec]:
        """The rig's node processes, in start order (recorder first, so it misses nothing)."""
        extra = self.parameters
        remaps = {'/clock': f'{self.namespace}/clock'} if self.fast_clock else {}
        sim_time = {'use_sim_time': True} if self.fast_clock else {}
        sp = dict(sim_time)
        if self.preset:
            sp['preset'] = self.preset
        if self.profile:
            sp['profile'] = self.profile
        sim = {'condition': self.condition, 'bearing': self.bearing, 'fast_clock': self.fast_clock}
        if self.model_mode:
            sim['model_mode'] = self.model_mode
        if self.duration_s:
            sim['duration_s'] = float(self.duration_s)
        rec = None
        if self.recorder is not None:
            rec = {'topics': list(RECORDER_TOPICS), **sim_time, **self.recorder,
                   **extra.get('recorder', {})}
        # The stream starts once the rig's own consumers of both accel topics are there, so the
        # diagnostic node and the bag get every block from block 0 on.
        topics = rec.get('topics') if rec is not None else None
        records_accel = rec is not None and (not [t for t in topics if t] or all(
            any(t.strip('/').endswith(a) for t in topics) for a in ('accel/triaxial',
                                                                    'accel/uniaxial')))
        sim['start_after_subscribers'] = int(self.diagnostic) + int(records_accel)
        # ... and, since the simulation sees a subscription before the subscription has matched
        # it (a volatile one drops what comes before; docs/rig.md), the speed profile (no block
        # before its first state) starts once those consumers logged their own side of the match.
        consumers = (['recorder'] if records_accel else []) + (
            ['diagnostic'] if self.diagnostic and 'accel_topics' not in extra.get('diagnostic',
                                                                                  {}) else [])
        gate = tuple((c, matched_text(f'{self.namespace}/accel/{s}'))
                     for c in consumers for s in ('triaxial', 'uniaxial'))
        # The profile's first state waits for every consumer of shaft_state (the simulation, the
        # diagnostic node, a recorder of it): the simulation starts its stream at the first state
        # it receives, and a diagnostic node that discovered speed_profile later than the
        # simulation would have no speed for its first windows (docs/fleet.md).
        records_speed = rec is not None and (not [t for t in topics if t] or any(
            t.strip('/').endswith('shaft_state') for t in topics))
        sp['wait_for_subscribers'] = 1 + int(self.diagnostic) + int(records_speed)
        out = []
        if rec is not None:
            out.append(self._spec('recorder', rec, remaps))
        if self.diagnostic:
            out.append(self._spec('diagnostic', {'bearing': self.bearing, **sim_time,
                                                 **extra.get('diagnostic', {})}, remaps))
        out.append(self._spec('simulation', {**sim, **extra.get('simulation', {})}, remaps))
        out.append(
            self._spec('speed_profile', {**sp, **extra.get('speed_profile', {})}, remaps, gate))
        return out

    def _spec(self, node: str, params: Dict[str, Any], remaps: Dict[str, str],
              start_after=()) -> NodeSpec:
        pkg, exe = NODE_EXECUTABLES[node]
        return NodeSpec(self.namespace, node, pkg, exe, params, dict(remaps), tuple(start_after))

    def bag_output(self, bag_dir: str, stamp: str) -> str:
        """The recorder's output folder unless the fleet file gives one."""
        return str(Path(bag_dir) / f'{self.name}_{stamp}')


@dataclasses.dataclass(frozen=True)
class Fleet:
    """A validated fleet file."""

    source: str
    rigs: List[Rig]
    domain_id: Optional[int] = None
    on_failure: str = 'keep_running'
    status_period_s: float = 5.0
    stop_timeout_s: float = 10.0
    monitor: bool = True
    bag_dir: str = 'bags'

    def nodes(self, stamp: str = 'run') -> List[NodeSpec]:
        """Every node process, in start order: the monitor (if on), then each rig's nodes.
        ``stamp`` names the recorders' default bag folders (``<bag_dir>/<rig>_<stamp>``)."""
        out = []
        if self.monitor:
            out.append(NodeSpec('', 'fleet_monitor', 'bearing_fleet', 'fleet_monitor',
                                {'rigs': [r.namespace for r in self.rigs], 'print_period_s': 0.0},
                                {}))
        for r in self.rigs:
            for n in r.nodes():
                if n.node == 'recorder' and not n.parameters.get('output'):
                    n = dataclasses.replace(n, parameters={**n.parameters,
                                                           'output': r.bag_output(self.bag_dir,
                                                                                                  stamp)})
                out.append(n)
        return out

    @staticmethod
    def params_document(nodes: Sequence[NodeSpec]) -> dict:
        """The ``--params-file`` document of these nodes (fully qualified node names)."""
        return {n.fqn: {'ros__parameters': dict(n.parameters)} for n in nodes}


def _err(source: str, where: str, msg: str) -> FleetFileError:
    return FleetFileError(f'{source}: {where}: {msg}')


def check_namespace(value: Any, source: str, where: str) -> str:
    """A rig namespace (``rig1``, ``/plant/rig1``) normalized to ``/rig1``; FleetFileError if not a
    valid ROS namespace (segments of letters, digits and ``_``, each starting with a letter)."""
    if not isinstance(value, str) or not value.strip('/'):
        raise _err(source, where, f'namespace = {value!r}: give a name like rig1 or /plant/rig1')
    segs = value.strip().strip('/').split('/')
    for s in segs:
        if not _SEGMENT.fullmatch(s) or '__' in s:
            raise _err(source, where,
                       f'namespace = {value!r}: segment {s!r} is not a valid ROS name (letters, '
                                      "digits and '_', starting with a letter, no '__')")
    return '/' + '/'.join(segs)


def _typed(source, where, key, value, kind, lo=None, hi=None, choices=None):
    if kind is bool:
        if not isinstance(value, bool):
            raise _err(source, where, f'{key} = {value!r}: give true or false')
        return value
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise _err(source, where, f'{key} = {value!r}: give a number')
        value = float(value)
    elif kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _err(source, where, f'{key} = {value!r}: give an integer')
    elif kind is str:
        if not isinstance(value, str):
            raise _err(source, where, f'{key} = {value!r}: give a string')
    if lo is not None and not (lo <= value <= hi):
        raise _err(source, where, f'{key} = {value!r}: allowed {lo} .. {hi}')
    if choices is not None and value not in choices:
        raise _err(source, where, f'{key} = {value!r} is not one of: {", ".join(choices)}')
    return value


def _unknown(source, where, doc: dict, allowed: Sequence[str]) -> None:
    bad = [k for k in doc if k not in allowed]
    if bad:
        raise _err(source, where,
                   f'unknown key{"s" if len(bad) > 1 else ""} {", ".join(map(repr, bad))}; '
                                  f'allowed: {", ".join(allowed)}')


def _rig(source: str, where: str, doc: dict, presets, bearings) -> Rig:
    _unknown(source, where, doc, RIG_KEYS)
    g = doc.get
    preset = _typed(source, where, 'preset', g('preset', ''), str)
    if presets is not None and preset and preset not in presets:
        raise _err(source, where,
                   f'preset = {preset!r} is unknown; valid presets: {", ".join(presets)}')
    profile = _typed(source, where, 'profile', g('profile', ''), str,
                     choices=PROFILES if g('profile') else None)
    if preset and profile:
        raise _err(source, where,
                   'give preset or profile, not both (a preset is a complete profile)')
    bearing = _typed(source, where, 'bearing', g('bearing', 'ER16K'), str)
    if bearings is not None and bearing not in bearings:
        raise _err(source, where,
                   f'bearing = {bearing!r} is not in the catalog; valid: {", ".join(bearings)}')
    rec = g('recorder', False)
    if isinstance(rec, bool):
        rec = {} if rec else None
    elif isinstance(rec, dict):
        rec = dict(rec)
    else:
        raise _err(source, where,
                   f'recorder = {rec!r}: give true, false or a mapping of recorder parameters')
    params = g('parameters', {}) or {}
    if not isinstance(params, dict):
        raise _err(source, where, 'parameters: give a mapping of node name -> {parameter: value}')
    _unknown(source, f'{where}: parameters', params, tuple(NODE_EXECUTABLES))
    for node, p in params.items():
        if not isinstance(p, dict):
            raise _err(source, f'{where}: parameters: {node}',
                       f'give a mapping parameter: value, not {p!r}')
        for k in p:
            if not isinstance(k, str) or not re.fullmatch(r'[A-Za-z][A-Za-z0-9_.]*', k):
                raise _err(source, f'{where}: parameters: {node}',
                           f'{k!r} is not a parameter name')
    return Rig(
        namespace=check_namespace(doc.get('namespace'), source, where),
        preset=preset, profile=profile,
        condition=_typed(source, where, 'condition', g('condition', 'healthy'), str,
                         choices=CONDITIONS),
        model_mode=_typed(source, where, 'model_mode', g('model_mode', ''), str,
                          choices=MODEL_MODES if g('model_mode') is not None else None),
        bearing=bearing,
        fast_clock=_typed(source, where, 'fast_clock', g('fast_clock', False), bool),
        duration_s=_typed(source, where, 'duration_s', g('duration_s', 0.0), float, 0.0, 1e9),
        diagnostic=_typed(source, where, 'diagnostic', g('diagnostic', True), bool),
        recorder=rec,
        parameters={k: dict(v) for k, v in params.items()})


def parse_fleet(doc: Any, source: str = '<fleet>', presets: Optional[Sequence[str]] = None,
                bearings: Optional[Sequence[str]] = None) -> Fleet:
    """Validate a fleet document (the YAML, loaded).

    Parameters
    ----------
    doc : Any
        The loaded YAML.
    source : str
        File name for the messages.
    presets, bearings : sequence of str, optional
        Valid speed-profile presets and catalog bearings; None = not checked.

    Raises
    ------
    FleetFileError
        Naming the file, the rig (``rigs[1] (rig2)``) and the field, and what is allowed.
    """
    if not isinstance(doc, dict):
        raise FleetFileError(f'{source}: the fleet file must be a mapping with a rigs: list (see '
                             'docs/fleet.md)')
    _unknown(source, 'top level', doc, FLEET_KEYS)
    rigs = doc.get('rigs')
    if not isinstance(rigs, list) or not rigs:
        raise _err(source, 'rigs', 'give a non-empty list of rigs, each with a namespace')
    defaults = doc.get('defaults', {}) or {}
    if not isinstance(defaults, dict):
        raise _err(source, 'defaults', 'give a mapping of rig keys')
    if 'namespace' in defaults:
        raise _err(source, 'defaults', 'namespace cannot have a default: every rig needs its own')
    _unknown(source, 'defaults', defaults, RIG_KEYS)
    out: List[Rig] = []
    seen: Dict[str, str] = {}
    for i, r in enumerate(rigs):
        label = f'rigs[{i}]'
        if not isinstance(r, dict):
            raise _err(source, label, f'each rig is a mapping with a namespace, not {r!r}')
        if isinstance(r.get('namespace'), str):
            label += f' ({r["namespace"]})'
        merged = {**defaults, **r}
        if isinstance(defaults.get('parameters'), dict) and isinstance(r.get('parameters'), dict):
            merged['parameters'] = {n: {**defaults['parameters'].get(n, {}),
                                        **r['parameters'].get(n, {})}
                                    for n in {*defaults['parameters'], *r['parameters']}}
        rig = _rig(source, label, merged, presets, bearings)
        for other_ns, other in seen.items():
            if rig.namespace == other_ns:
                raise _err(source, label,
                           f'namespace {rig.namespace} is also the namespace of {other}: every '
                                          'rig needs its own')
            if (rig.namespace.startswith(other_ns + '/')
                    or other_ns.startswith(rig.namespace + '/')):
                raise _err(source, label,
                           f'namespace {rig.namespace} nests with {other} ({other_ns}): their '
                                          'topics would mix; give rigs sibling namespaces')
        seen[rig.namespace] = label
        out.append(rig)
    g = doc.get
    dom = g('domain_id')
    return Fleet(
        source=source, rigs=out,
        domain_id=None if dom is None else _typed(source, 'domain_id', 'domain_id', dom, int, 0,
                                                  232),
        on_failure=_typed(source, 'on_failure', 'on_failure', g('on_failure', 'keep_running'), str,
                          choices=ON_FAILURE),
        status_period_s=_typed(source, 'status_period_s', 'status_period_s',
                               g('status_period_s', 5.0), float, 0.0, 86400.0),
        stop_timeout_s=_typed(source, 'stop_timeout_s', 'stop_timeout_s',
                              g('stop_timeout_s', 10.0), float, 0.1, 600.0),
        monitor=_typed(source, 'monitor', 'monitor', g('monitor', True), bool),
        bag_dir=_typed(source, 'bag_dir', 'bag_dir', g('bag_dir', 'bags'), str))


def catalog_names() -> tuple:
    """(presets, bearings) known to the installed packages, for :func:`parse_fleet`."""
    from bearing_common.catalog import bearing_names
    from bearing_sim.rig.profiles import preset_names
    return preset_names(), bearing_names()


def load_fleet(path, names: Optional[Callable[[], tuple]] = catalog_names) -> Fleet:
    """Read and validate a fleet file (see :func:`parse_fleet`); ``names`` gives the valid presets
    and bearings (None: not checked)."""
    path = Path(path)
    try:
        text = path.read_text(encoding='utf-8')
    except OSError as exc:
        raise FleetFileError(f'{path}: cannot read the fleet file ({exc.strerror})') from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise FleetFileError(f'{path}: not valid YAML: {exc}') from None
    presets, bearings = names() if names is not None else (None, None)
    return parse_fleet(doc, str(path), presets, bearings)


def resolve_fleet_file(name: str) -> Path:
    """A path, or the name of a fleet file bundled in ``share/bearing_fleet/config``."""
    p = Path(name)
    if p.exists() or p.suffix in ('.yaml', '.yml') or os.sep in name:
        return p
    try:
        from ament_index_python.packages import get_package_share_directory
        bundled = Path(get_package_share_directory('bearing_fleet')) / 'config' / f'{name}.yaml'
    except Exception:       # noqa: BLE001 - not installed: fall through to the path as given
        return p
    return bundled if bundled.exists() else p
