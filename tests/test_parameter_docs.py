"""Each node's declared parameters and defaults agree with its parameter table in the docs
(docs/rig.md, docs/diagnostics.md, docs/bags.md, docs/fleet.md, docs/foxglove.md) and with the
shipped rig.yaml.

The nodes are instantiated under rclpy in this process, so what is compared is what the
node declares, not what its source looks like; the docs' markdown tables are parsed.
A parameter that is declared but not documented, documented but not declared, or whose
documented default differs, fails with its name.
"""
import math
import re

import pytest
import yaml

from rigtest import ROOT

DOCS = ROOT / 'docs'
BAG = ROOT / 'bags' / 'cwru_OR007_6_0'
AUTOMATIC = {'use_sim_time', 'start_type_description_service'}    # declared by rclpy itself


def _split_top(cell: str):
    """Split at commas outside brackets: '[1, 2], 3' -> ['[1, 2]', '3']."""
    out, depth, cur = [], 0, ''
    for ch in cell:
        depth += ch == '['
        depth -= ch == ']'
        if ch == ',' and depth == 0:
            out.append(cur)
            cur = ''
        else:
            cur += ch
    return [c.strip() for c in out + [cur]]


def _value(text: str):
    v = re.sub(r'\s*\([^)]*\)$', '', text.replace('`', '').strip())    # "[] (all)" -> "[]"
    if v in ('""', "''", ''):
        return ''
    if 'pi' in v:
        return eval(v, {'__builtins__': {}}, {'pi': math.pi})           # "-pi/2", "[pi/2, 0]"
    return yaml.safe_load(v)


def doc_table(md: str, heading: str) -> dict:
    """name -> documented default of the first parameter table after ``heading``."""
    lines = (DOCS / md).read_text().splitlines()
    start = next(i for i, ln in enumerate(lines)
                 if ln.startswith('#') and ln.lstrip('#').strip().startswith(heading))
    rows, in_table = {}, False
    for ln in lines[start + 1:]:
        if ln.startswith('#'):
            break
        if ln.startswith('| parameter') or ln.startswith('| name'):
            in_table = True
            continue
        if in_table and not ln.startswith('|'):
            break
        if not in_table or ln.startswith('|---'):
            continue
        cells = [c.strip() for c in ln.strip().strip('|').split('|')]
        names = re.findall(r'`(\w+)`', cells[0])
        values = _split_top(cells[1]) if len(names) > 1 else [cells[1]]
        if len(values) == 1:
            values *= len(names)                # one default for all names of the row
        assert len(values) == len(names), \
            f'{md}: row {ln!r}: {len(names)} names, {len(values)} defaults'
        for n, v in zip(names, values):
            rows[n] = v
    assert rows, f'no parameter table after {heading!r} in {md}'
    return rows


def _norm(v):
    if isinstance(v, (list, tuple)) or type(v).__name__ == 'array':
        v = list(v)
        return [] if v == [''] else v          # [''] is how ROS 2 spells an empty string list
    return v


def _same(a, b) -> bool:
    a, b = _norm(a), _norm(b)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)
    return a == b


#: Overrides the fixture gives, by node: the bridge serves on a free port of this host only, so
#: it never collides with a bridge that runs on the machine (its port default is not compared).
OVERRIDES = {'foxglove_bridge': {'port': 0, 'address': '127.0.0.1'}}


@pytest.fixture(scope='module')
def declared(tmp_path_factory):
    """node name -> {parameter: default} as each node declares them (no overrides but
    OVERRIDES)."""
    import os

    import rclpy
    from bearing_foxglove.foxglove_bridge import FoxgloveBridge

    from bearing_bag.player import Player
    from bearing_bag.recorder import Recorder
    from bearing_diag.diagnostic import DiagnosticNode
    from bearing_fleet.fleet_monitor import FleetMonitorNode
    from bearing_sim.simulation import SimulationNode
    from bearing_sim.speed_profile import SpeedProfileNode
    tmp = tmp_path_factory.mktemp('root')
    os.environ['BEARING_RIG_ROOT'] = str(tmp)    # the recorder's default bag
    params = tmp / 'overrides.yaml'               # node-scoped: applies to that node only
    params.write_text(yaml.safe_dump({n: {'ros__parameters': p} for n, p in OVERRIDES.items()}))
    rclpy.init(args=['x', '--ros-args', '--params-file', str(params)])
    out = {}
    try:
        for make in (SpeedProfileNode, SimulationNode, DiagnosticNode, Recorder,
                     lambda: Player(str(BAG)), FleetMonitorNode, FoxgloveBridge):
            node = make()
            out[node.get_name()] = {n: p.value for n, p in node._parameters.items()}
            for hook in ('finish', 'stop'):          # the recorder's writer, the player's thread
                if hasattr(node, hook):
                    getattr(node, hook)()
            node.destroy_node()
    finally:
        rclpy.try_shutdown()
        os.environ.pop('BEARING_RIG_ROOT', None)
    return out


DOC_TABLES = [('speed_profile', 'rig.md', 'speed_profile'), ('simulation', 'rig.md', 'simulation'),
              ('diagnostic', 'diagnostics.md', 'Parameters'), ('recorder', 'bags.md', 'Recorder'),
              ('player', 'bags.md', 'Player'), ('fleet_monitor', 'fleet.md', 'The aggregator'),
              ('foxglove_bridge', 'foxglove.md', 'Parameters')]
#: Documented defaults not compared: the player's bag ("first argument") and what OVERRIDES sets.
NOT_A_VALUE = {('player', 'bag')} | {(n, p) for n, ps in OVERRIDES.items() for p in ps}


@pytest.mark.parametrize('node,md,heading', DOC_TABLES)
def test_docs_table_lists_every_parameter_with_its_default(declared, node, md, heading):
    doc = doc_table(md, heading)
    have = declared[node]
    assert sorted(set(doc) - set(have)) == [], \
        f'{md} documents parameters that {node} does not declare'
    assert sorted(set(have) - set(doc) - AUTOMATIC) == [], \
        f'{node} declares parameters {md} does not list'
    wrong = {n: (doc[n], have[n]) for n in doc
             if (node, n) not in NOT_A_VALUE and not _same(_value(doc[n]), have[n])}
    assert not wrong, f'{md} defaults (documented, declared) differ: {wrong}'


def _rig_yaml():
    # ROS convention <pkg>/config
    for p in (ROOT / 'bearing_sim' / 'config' / 'rig.yaml',
              ROOT / 'bearing_sim' / 'bearing_sim' / 'config' / 'rig.yaml'):
        if p.is_file():
            return yaml.safe_load(p.read_text())
    pytest.fail('bearing_sim config rig.yaml not found')


@pytest.mark.parametrize('node', ['speed_profile', 'simulation'])
def test_shipped_rig_yaml_holds_the_declared_defaults(declared, node):
    """rig.yaml says it lists every parameter with its default (except preset); what both
    rig nodes share (the gearbox) sits once in its ``/**`` section, which applies to every node."""
    doc = _rig_yaml()
    params = {**doc.get('/**', {}).get('ros__parameters', {}),
              **doc[f'/**/{node}']['ros__parameters']}
    have = declared[node]
    assert sorted(set(params) - set(have)) == [], \
        f'rig.yaml sets parameters {node} does not declare'
    assert sorted(set(have) - set(params) - AUTOMATIC) == [], \
        f'rig.yaml misses parameters of {node}'
    wrong = {n: (v, have[n]) for n, v in params.items() if n != 'preset' and not _same(v, have[n])}
    assert not wrong, f'rig.yaml values (file, declared default) differ: {wrong}'


def test_documented_presets_are_the_bundled_ones():
    from bearing_sim.rig.profiles import preset_names
    lines = (DOCS / 'rig.md').read_text().splitlines()
    row = next(ln for ln in lines if ln.startswith('| `preset`'))
    assert sorted(c.strip() for c in row.split('|')[3].split(',')) == sorted(preset_names())
