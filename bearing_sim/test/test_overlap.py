"""Fast /clock mode's overlap (bearing_sim.overlap): each block's model on a worker thread
beside the chain of the block before, with the samples of one block at a time bit for bit."""
import math

import numpy as np
import pytest

from bearing_common.node import defaults
from bearing_sim.emulator import RigEmulator
from bearing_sim.model import BearingModel, ModelConfig, ModelDivergedError
from bearing_sim.overlap import ModelOverlap
from bearing_sim.parameters import SIMULATION, rig_defaults
from bearing_sim.rig.rig_file import load_rig

W_SHAFT = 2 * math.pi * 10.0      # shaft speed at the start of the ramp [rad/s]


@pytest.fixture(scope='module')
def seed_rig():
    return load_rig('seed_gearbox')


def started(rig, mode):
    """An emulator with its stream started on a 10 -> 15 Hz ramp over 2 s (speed knots every
    20 ms, as speed_profile sends them), a health switch to an outer-race spall requested in
    block 3."""
    p = defaults(SIMULATION)
    p.update(rig_defaults(rig))
    p['model_mode'] = mode
    emu = RigEmulator(p, rig)
    emu.sched.start(0)
    ratio = emu.gearbox.motor_ratio
    for j in range(101):
        w = W_SHAFT * (1.0 + 0.5 * j / 100)
        emu.track.add(0.02 * j, w, w * ratio)
    emu.request_health([('condition', 'outer_race')], int(0.35e9))
    return emu


@pytest.mark.parametrize('mode', ['reduced', 'multibody'])
def test_overlapped_blocks_are_the_blocks_of_one_at_a_time(seed_rig, mode):
    n = 6
    serial, switches = [], []
    emu = started(seed_rig, mode)
    for _ in range(n):
        switches.append(emu.take_health_switch())
        serial.append(emu.compute())
        emu.advance()
    emu = started(seed_rig, mode)
    over = ModelOverlap(emu)
    got, switched = [], []
    try:
        for k in range(n):
            assert emu.sched.k == k
            sw, before = over.next_block()
            switched.append(sw)
            if before is not None:
                got.append(before)
            assert emu.sched.k == k + 1 and over.pending
        got.append(over.flush())
    finally:
        over.close()
    assert not over.pending and over.flush() is None
    assert switched == switches and switches.index(True) == 4    # the first block after 0.35 s
    assert [b.k for b in got] == list(range(n))
    for b, s in zip(got, serial):
        assert b.samples.keys() == s.keys()
        for sid in s:
            assert np.array_equal(b.samples[sid], s[sid])      # bit for bit
        assert 0.0 < b.cpu_s and 0.0 < b.wall_s
    # the spall is in the samples after the switch: the blocks differ from a healthy run's
    assert not np.array_equal(got[5].samples['uniaxial'], serial[0]['uniaxial'])


def test_a_diverged_block_is_raised_with_its_index_and_nothing_of_it_returned(seed_rig):
    """The model raises on the worker; the caller learns it at the next call, with the block's
    index (not the one being begun), and the node's message names that block."""
    emu = started(seed_rig, 'multibody')
    # the longest step (one per output sample) at 50 kN explodes in the first block
    emu.model = BearingModel(ModelConfig(output_rate_hz=emu.p['model_rate_hz'],
                                         max_step_s=1e-4, radial_load_n=50000.0))
    over = ModelOverlap(emu)
    try:
        assert over.next_block() == (False, None)          # block 0 integrates
        with pytest.raises(ModelDivergedError) as e:
            over.next_block()                               # begins block 1: block 0 raises
    finally:
        over.close()
    assert e.value.block == 0 and emu.sched.k == 1 and not over.pending
    assert 'diverged at block 0:' in emu.diverged_text(e.value)
