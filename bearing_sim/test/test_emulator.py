"""The simulated rig without ROS (bearing_sim.emulator): the given parameters over the rig file,
the errors naming them, the health switch at a block boundary, a warm-up that leaves the stream
alone."""
import math

import numpy as np
import pytest

from bearing_common.errors import ParameterError
from bearing_common.node import defaults
from bearing_sim.emulator import RigEmulator
from bearing_sim.parameters import SIMULATION, rig_defaults
from bearing_sim.rig.rig_file import load_rig

W_SHAFT = 2 * math.pi * 10.0      # shaft speed of the test blocks [rad/s]


def params(rig, **given):
    """The node's parameter values: the table's defaults, the rig file's, then ``given``."""
    p = defaults(SIMULATION)
    p.update(rig_defaults(rig))
    p.update({'model_mode': 'reduced', **given})
    return p


@pytest.fixture(scope='module')
def seed_rig():
    return load_rig('seed_gearbox')


@pytest.fixture(scope='module')
def cwru():
    return load_rig('cwru_stand')


def started(emu, until_s=10.0):
    """Start the stream at node-clock time 0 with a constant speed known up to ``until_s``."""
    emu.sched.start(0)
    ratio = emu.gearbox.motor_ratio
    emu.track.add(0.0, W_SHAFT, W_SHAFT * ratio)
    emu.track.add(until_s, W_SHAFT, W_SHAFT * ratio)
    return emu


def blocks(emu, n):
    out = []
    for _ in range(n):
        out.append(emu.compute())
        emu.advance()
    return out


def test_only_the_given_parameters_override_the_rig_file(cwru):
    p = params(cwru, uniaxial_rate_hz=24000.0)
    rate = {s.sensor_id: s.rate_hz for s in RigEmulator(p, cwru).streams}
    assert rate == {'uniaxial': 12000.0}                    # the rig file's rate: not given
    emu = RigEmulator(p, cwru, ['uniaxial_rate_hz'])
    assert {s.sensor_id: s.rate_hz for s in emu.streams} == {'uniaxial': 24000.0}
    assert emu.chain.n_stream['uniaxial'] == 2400           # 0.1 s blocks
    assert "overridden by parameters: uniaxial_rate_hz;" in emu.describe(fast=True)
    assert 'rig cwru_stand' in emu.describe(fast=True)


@pytest.mark.parametrize('given, words', [
    ({'triaxial_rate_hz': 25600.0}, ['parameter triaxial_rate_hz', 'no stream']),
    ({'bearing': 'NO_SUCH_BEARING'}, ['bearing', 'NO_SUCH_BEARING']),
    ({'condition': 'outer_race', 'defect_depth_m': 0.009}, ['defect_depth_m']),
])
def test_a_bad_parameter_is_refused_naming_it(cwru, given, words):
    with pytest.raises(ParameterError) as e:
        RigEmulator(params(cwru, **given), cwru, given)
    assert all(w in str(e.value) for w in words), str(e.value)


def test_a_shaft_state_of_another_gearbox_is_refused(seed_rig):
    emu = RigEmulator(params(seed_rig), seed_rig)
    emu.check_ratio(1.0 / emu.gearbox.motor_ratio)
    emu.check_ratio(0.0)                                    # not stated: accepted
    with pytest.raises(ParameterError, match='parameter gear_teeth'):
        emu.check_ratio(1.0)


def test_blocks_have_the_stream_shapes_and_the_warm_up_leaves_them_alone(seed_rig):
    p = params(seed_rig, condition='outer_race')
    warm = RigEmulator(p, seed_rig)
    warm.warm_up()
    a, b = blocks(started(warm), 2), blocks(started(RigEmulator(p, seed_rig)), 2)
    for x, y in zip(a, b):
        assert {k: v.shape for k, v in x.items()} == {'triaxial': (3, 2560), 'uniaxial': (2, 5120)}
        for k in x:
            assert np.array_equal(x[k], y[k])               # bit for bit
    assert not np.array_equal(a[0]['uniaxial'], a[1]['uniaxial'])
    assert warm.sched.k == 2


def test_a_health_change_before_the_stream_applies_at_once(seed_rig):
    emu = RigEmulator(params(seed_rig), seed_rig)
    assert emu.request_health([('condition', 'inner_race')], now_ns=0) is None
    assert emu.health['condition'] == 'inner_race' and emu.pending_health is None
    with pytest.raises(ValueError, match='condition'):
        emu.request_health([('condition', 'cracked')], now_ns=0)
    assert emu.health['condition'] == 'inner_race'


def test_a_health_switch_takes_effect_at_the_first_block_boundary_after_it(seed_rig):
    emu = started(RigEmulator(params(seed_rig), seed_rig))
    t_req = 0.05                                            # inside block 0's model window
    assert emu.request_health([('condition', 'outer_race')], int(t_req * 1e9)) == t_req
    assert emu.health['condition'] == 'healthy'
    assert not emu.take_health_switch()                     # block 0: its window started before
    blocks(emu, 1)
    assert emu.sched.window(1)[0] >= t_req
    assert emu.take_health_switch()                         # block 1
    assert emu.health['condition'] == 'outer_race' and emu.pending_health is None
    assert not emu.take_health_switch()


def test_reading_a_blocks_model_window_leaves_its_health_switch_to_compute(seed_rig):
    emu = started(RigEmulator(params(seed_rig), seed_rig))
    emu.request_health([('condition', 'outer_race')], 10 ** 7)
    blocks(emu, 1)                                          # block 1 is the switch's
    emu.model_window()
    assert emu.health['condition'] == 'healthy' and emu.pending_health is not None
    emu.compute()
    assert emu.health['condition'] == 'outer_race' and emu.pending_health is None


def test_a_second_request_builds_on_the_pending_one(seed_rig):
    emu = started(RigEmulator(params(seed_rig), seed_rig))
    emu.request_health([('condition', 'outer_race')], 10 ** 7)
    emu.request_health([('defect_depth_m', 1e-4)], 2 * 10 ** 7)
    blocks(emu, 1)
    assert emu.take_health_switch()
    assert (emu.health['condition'], emu.health['defect_depth_m']) == ('outer_race', 1e-4)


@pytest.mark.parametrize('mode', ['multibody', 'reduced'])
def test_integrating_a_block_as_its_states_arrive_gives_the_same_samples(seed_rig, mode):
    """precompute (real time: the model integrated up to each state as it comes) against one
    call per block: bit for bit, on a speed ramp (a sample integrated past the last state would
    see a held speed and differ), with a health switch in between."""
    p = params(seed_rig, model_mode=mode)
    ratio = RigEmulator(p, seed_rig).gearbox.motor_ratio
    states = [(0.001 + 0.02 * j, W_SHAFT * (1.0 + 0.5 * j / 30)) for j in range(40)]

    integrated = []                   # samples of the current block integrated ahead

    def run(ahead):
        emu = RigEmulator(p, seed_rig)
        emu.sched.start(0)
        out, fed = [], 0
        for k in range(5):
            if k == 2:
                emu.request_health([('condition', 'outer_race')], int(0.15e9))
            while not emu.track.covers(*emu.sched.window(k)):
                t, w = states[fed]
                emu.track.add(t, w, w * ratio)
                fed += 1
                if ahead:
                    emu.precompute()
                    integrated.append(emu.model.sample_index - k * emu.chain.n_model)
            if not ahead:
                emu.take_health_switch()
            out.append(emu.compute())
            emu.advance()
        return out, emu.health['condition'], emu

    whole, ahead = run(False), run(True)
    assert whole[1] == ahead[1] == 'outer_race'
    assert ahead[2].model.sample_index == 5 * ahead[2].chain.n_model
    assert max(integrated) > 0.7 * ahead[2].chain.n_model     # most of a block ahead
    for x, y in zip(whole[0], ahead[0]):
        for k in x:
            assert np.array_equal(x[k], y[k])
