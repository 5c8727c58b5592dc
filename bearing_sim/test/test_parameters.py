"""The rig nodes' parameter tables against the shipped config/rig.yaml and docs/rig.md."""
import re

import pytest
import yaml

from bearing_sim.parameters import GEAR_TEETH, SIMULATION, SPEED_PROFILE
from bearing_sim.rig.gearbox import Gearbox
from bearing_sim.rig.profiles import SEED_FIRST_STAGE_RATIO, config_dir, preset_names

ROOT = config_dir().parents[1]


def _yaml_params(node: str) -> dict:
    """Parameters rig.yaml gives ``node``: the ``/**`` section merged with ``/**/<node>``."""
    doc = yaml.safe_load((config_dir() / 'rig.yaml').read_text())
    out = dict(doc.get('/**', {}).get('ros__parameters', {}))
    out.update(doc[f'/**/{node}']['ros__parameters'])
    return out


@pytest.mark.parametrize('node, table', [('speed_profile', SPEED_PROFILE), ('simulation', SIMULATION)])
def test_rig_yaml_lists_every_parameter_with_its_default(node, table):
    given = _yaml_params(node)
    declared = {p.name: p.default for p in table}
    assert set(given) == set(declared), f'{node}: rig.yaml and the node differ in {set(given) ^ set(declared)}'
    for name, default in declared.items():
        if name == 'preset':        # the file selects a preset; the node default is none
            assert default == '' and given[name] in preset_names()
            continue
        assert given[name] == pytest.approx(default), f'{node}.{name}: rig.yaml {given[name]!r}, node {default!r}'


@pytest.mark.parametrize('table', [SPEED_PROFILE, SIMULATION])
def test_docs_parameter_tables_name_every_parameter(table):
    doc = (ROOT / 'docs' / 'rig.md').read_text()
    in_tables = set(re.findall(r'^\|[^|]*?`(\w+)`', doc, re.M)) | set(re.findall(r'`(\w+)`(?=[^|\n]*\|)', doc))
    missing = [p.name for p in table if p.name not in in_tables]
    assert not missing, f'docs/rig.md has no table row for {missing}'


def test_gearbox_has_one_source():
    """Both nodes declare the same gear_teeth entry, and the seed ratio constant is its first stage."""
    assert sum(p is GEAR_TEETH for p in SPEED_PROFILE) == 1 and sum(p is GEAR_TEETH for p in SIMULATION) == 1
    assert not any(p.name == 'first_stage_ratio' for p in SPEED_PROFILE)
    assert SEED_FIRST_STAGE_RATIO == Gearbox.from_teeth(GEAR_TEETH.default).first_stage_ratio == 80 / 32
    doc = yaml.safe_load((config_dir() / 'rig.yaml').read_text())
    assert 'gear_teeth' in doc['/**']['ros__parameters']
    assert all('gear_teeth' not in doc[f'/**/{n}']['ros__parameters'] for n in ('speed_profile', 'simulation'))


def test_config_dir_is_the_source_tree_when_run_from_it():
    assert config_dir() == ROOT / 'bearing_sim' / 'config'
    assert {'seed_100rpm', 'seed_600rpm', 'seed_ramp'} <= set(preset_names())
