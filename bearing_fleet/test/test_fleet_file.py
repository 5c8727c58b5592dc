"""The fleet file: validation errors name the rig and the field; nodes and their parameters."""
import pytest
import yaml

from bearing_fleet.errors import FleetFileError
from bearing_fleet.fleet_file import load_fleet, parse_fleet

PRESETS = ('seed_600rpm', 'seed_ramp')
BEARINGS = ('ER16K', 'SKF_6205_2RS')


def parse(doc):
    return parse_fleet(doc, 'f.yaml', PRESETS, BEARINGS)


@pytest.mark.parametrize('doc, words', [
    ([], ['f.yaml', 'mapping', 'rigs']),
    ({'rigs': []}, ['rigs', 'non-empty']),
    ({'rig': [{'namespace': 'a'}]}, ['top level', "'rig'", 'allowed']),
    ({'rigs': [{'namespace': 'rig1'}, {'namespace': '/rig1'}]},
     ['rigs[1] (/rig1)', 'also the namespace of',
                                                                  'rigs[0] (rig1)']),
    ({'rigs': [{'namespace': 'plant'}, {'namespace': 'plant/rig1'}]}, ['rigs[1]', 'nests with']),
    ({'rigs': [{'namespace': '1rig'}]}, ['rigs[0] (1rig)', "segment '1rig'", 'valid ROS name']),
    ({'rigs': [{'namespace': 'rig-1'}]}, ['rigs[0]', "'rig-1'"]),
    ({'rigs': [{'namespace': 'a__b'}]}, ["'__'"]),
    ({'rigs': [{'preset': 'seed_600rpm'}]}, ['rigs[0]', 'namespace = None']),
    ({'rigs': [{'namespace': 'r', 'conditon': 'ball'}]},
     ['rigs[0] (r)', "unknown key 'conditon'", 'condition']),
    ({'rigs': [{'namespace': 'r', 'condition': 'cracked'}]},
     ['rigs[0] (r)', 'condition', 'outer_race']),
    ({'rigs': [{'namespace': 'r', 'model_mode': 'full'}]}, ['model_mode', 'multibody']),
    ({'rigs': [{'namespace': 'r', 'preset': 'seed_601rpm'}]},
     ['preset', 'seed_601rpm', 'seed_600rpm']),
    ({'rigs': [{'namespace': 'r', 'preset': 'seed_600rpm', 'profile': 'ramp'}]},
     ['preset or profile']),
    ({'rigs': [{'namespace': 'r', 'bearing': 'ER16'}]}, ['bearing', 'catalog', 'ER16K']),
    ({'rigs': [{'namespace': 'r', 'fast_clock': 'yes'}]}, ['fast_clock', 'true or false']),
    ({'rigs': [{'namespace': 'r', 'duration_s': -1}]}, ['duration_s', 'allowed']),
    ({'rigs': [{'namespace': 'r', 'recorder': 'on'}]}, ['recorder', 'mapping']),
    ({'rigs': [{'namespace': 'r', 'parameters': {'simulator': {}}}]},
     ['parameters', "'simulator'", 'simulation']),
    ({'rigs': [{'namespace': 'r', 'parameters': {'simulation': 3}}]},
     ['parameters: simulation', 'mapping']),
    ({'defaults': {'namespace': 'x'}, 'rigs': [{'namespace': 'r'}]}, ['defaults', 'namespace']),
    ({'defaults': {'colour': 1}, 'rigs': [{'namespace': 'r'}]}, ['defaults', "'colour'"]),
    ({'on_failure': 'panic', 'rigs': [{'namespace': 'r'}]},
     ['on_failure', 'keep_running', 'stop_fleet']),
    ({'domain_id': 300, 'rigs': [{'namespace': 'r'}]}, ['domain_id', '0 .. 232']),
])
def test_invalid_fleet_files_name_the_rig_and_the_field(doc, words):
    with pytest.raises(FleetFileError) as e:
        parse(doc)
    for w in words:
        assert w in str(e.value), (w, str(e.value))


def test_nodes_of_a_rig_carry_its_namespace_and_parameters():
    f = parse({'defaults': {'preset': 'seed_600rpm', 'parameters': {'simulation': {'seed': 1}}},
               'rigs': [{'namespace': 'rig1'},
                        {'namespace': '/plant/rig2', 'condition': 'outer_race', 'recorder': True,
                         'parameters': {'simulation': {'radial_load_n': 800.0}}}]})
    assert [r.namespace for r in f.rigs] == ['/rig1', '/plant/rig2']
    nodes = f.nodes('T')
    assert [(n.rig, n.node) for n in nodes] == [
        ('', 'fleet_monitor'),
        ('/rig1', 'diagnostic'), ('/rig1', 'simulation'), ('/rig1', 'speed_profile'),
        ('/plant/rig2', 'recorder'), ('/plant/rig2', 'diagnostic'), ('/plant/rig2', 'simulation'),
        ('/plant/rig2', 'speed_profile')]
    by = {n.fqn: n for n in nodes}
    assert by['/fleet_monitor'].parameters['rigs'] == ['/rig1', '/plant/rig2']
    sim2 = by['/plant/rig2/simulation']
    assert sim2.ros_args('p.yaml') == ['--ros-args', '-r', '__ns:=/plant/rig2', '--params-file',
                                       'p.yaml']
    # defaults merge per node; the rig's own value wins
    assert sim2.parameters['seed'] == 1 and sim2.parameters['radial_load_n'] == 800.0
    assert (sim2.parameters['condition'] == 'outer_race'
            and by['/rig1/simulation'].parameters['condition'] == 'healthy')
    # the stream waits for the rig's diagnostic node and recorder, so neither misses a block
    assert sim2.parameters['start_after_subscribers'] == 2
    assert by['/rig1/simulation'].parameters['start_after_subscribers'] == 1
    rec = by['/plant/rig2/recorder'].parameters
    assert rec['output'] == 'bags/plant_rig2_T' and 'accel/triaxial' in rec['topics']
    assert all(not t.startswith('/') for t in rec['topics'])      # the rig's own topics only
    # its first state waits for every shaft_state consumer: simulation, diagnostic (, recorder)
    assert by['/rig1/speed_profile'].parameters == {'preset': 'seed_600rpm',
                                                    'wait_for_subscribers': 2}
    assert by['/plant/rig2/speed_profile'].parameters['wait_for_subscribers'] == 3
    # ... and the speed profile (no block before its first state) until those consumers have
    # matched the simulation on their side (their log line, bearing_common.node.match_logging)
    assert by['/plant/rig2/speed_profile'].start_after == tuple(
        (c, f'/plant/rig2/accel/{s}: matched') for c in ('recorder', 'diagnostic')
        for s in ('triaxial', 'uniaxial'))
    assert by['/rig1/speed_profile'].start_after == (('diagnostic',
                                                      '/rig1/accel/triaxial: matched'),
                                                     ('diagnostic',
                                                      '/rig1/accel/uniaxial: matched'))
    assert all(not n.start_after for n in nodes if n.node != 'speed_profile')


def test_fast_clock_rigs_get_a_clock_of_their_own():
    f = parse({
        'rigs': [{'namespace': 'a', 'fast_clock': True, 'diagnostic': False}, {'namespace': 'b'}]})
    by = {n.fqn: n for n in f.nodes()}
    assert by['/a/simulation'].remaps == {'/clock': '/a/clock'}
    assert by['/a/simulation'].parameters['fast_clock'] is True
    assert by['/a/speed_profile'].parameters['use_sim_time'] is True
    assert ('-r' in by['/a/speed_profile'].ros_args()
            and '/clock:=/a/clock' in by['/a/speed_profile'].ros_args())
    assert by['/a/simulation'].parameters['start_after_subscribers'] == 0     # nobody to wait for
    assert by['/a/speed_profile'].start_after == ()
    # the simulation
    assert by['/a/speed_profile'].parameters['wait_for_subscribers'] == 1
    assert (by['/b/simulation'].remaps == {}
            and 'use_sim_time' not in by['/b/speed_profile'].parameters)


def test_the_sample_fleet_file_is_valid(tmp_path):
    from pathlib import Path
    f = load_fleet(Path(__file__).resolve().parents[1] / 'config' / 'two_rigs.yaml')
    assert [(r.namespace, r.condition) for r in f.rigs] == [('/rig1', 'healthy'),
                                                            ('/rig2', 'outer_race')]
    bad = tmp_path / 'bad.yaml'
    bad.write_text('rigs: [namespace: rig1\n')
    with pytest.raises(FleetFileError, match='bad.yaml: not valid YAML'):
        load_fleet(bad)
    with pytest.raises(FleetFileError, match='cannot read'):
        load_fleet(tmp_path / 'missing.yaml')
    # round trip through a params file: every node's parameters under its fully qualified name
    doc = yaml.safe_load(yaml.safe_dump(f.params_document(f.nodes())))
    assert doc['/rig2/simulation']['ros__parameters']['condition'] == 'outer_race'
