"""A simulated record of a rig at constant speed, without DDS: the library path of the simulation
node.

:func:`simulate_recording` runs the bearing model and the rig's signal chain block by block
(:class:`~bearing_sim.rig.stream.BlockSchedule`, :func:`~bearing_sim.rig.stream.model_inputs`,
:class:`~bearing_sim.model.BearingModel`, :class:`~bearing_sim.rig.chain.RigChain`: what the
``simulation`` node runs on each shaft state) and returns a
:class:`bearing_bag.recordings.Recording`, which :func:`bearing_bag.convert.recording_to_bag`
writes in the layout ``bag_convert`` gives a real recording. No ROS imports.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Dict, Optional

import numpy as np

from bearing_bag.recordings import Recording, Stream
from bearing_common.catalog import load_bearing
from bearing_common.units import INCH_M, rpm_to_rad_s

from .health import health_defect
from .model import BearingModel, ModelConfig
from .rig.chain import RigChain
from .rig.rig_file import RigFile, clock_to_angle_rad
from .rig.speed_track import ShaftSpeedTrack
from .rig.stream import BlockSchedule, model_inputs

__all__ = ['RecordSettings', 'simulate_recording', 'fault_label']


@dataclass
class RecordSettings:
    """What to simulate (SI units; None = the rig file's value).

    Attributes
    ----------
    condition : str
        healthy, inner_race, outer_race or ball.
    bearing : str
        The rig bearing (by its name in the rig file) the model simulates and the defect is in;
        '' = the rig's monitored one (CWRU: ``fan_end`` for a fan-end record).
    defect_diameter_m, defect_depth_m, defect_width_m : float or None
        Defect size [m]; width 0 = the diameter. None = the rig's ``defect``.
    defect_clock : float or None
        Outer race only: the defect's clock position (12 = top); None = the load zone centre.
    defect_track_offset_m : float or None
        Ball only: the spall's distance from the ball's rolling track [m] (None = the rig's).
    load : str
        Load setting name ('' = the rig's default).
    duration_s : float
        Recorded duration [s] (whole blocks).
    settle_s : float
        Simulated first and dropped [s]: the model's start from rest is not part of a real record.
    seed : int
    model_mode, integrator : str
        As the simulation node's parameters.
    model_rate_hz : float or None
    rates_hz : dict
        Stream sample rate by sensor id [Hz] (others: the rig's).
    radial_load_n, motor_speed_rpm : float or None
        Override the load setting's values.
    sensor_noise : bool
    catalog_file : str
        User catalog (as the node's ``catalog_file``).
    """

    condition: str = 'healthy'
    bearing: str = ''
    defect_diameter_m: Optional[float] = None
    defect_depth_m: Optional[float] = None
    defect_width_m: Optional[float] = None
    defect_clock: Optional[float] = None
    defect_track_offset_m: Optional[float] = None
    load: str = ''
    duration_s: float = 10.0
    settle_s: float = 0.5
    seed: int = 0
    model_mode: str = 'multibody'
    integrator: str = 'fast'
    model_rate_hz: Optional[float] = None
    rates_hz: Dict[str, float] = field(default_factory=dict)
    radial_load_n: Optional[float] = None
    motor_speed_rpm: Optional[float] = None
    sensor_noise: bool = True
    catalog_file: str = ''


def fault_label(condition: str, diameter_m: float, clock: Optional[float]) -> str:
    """CWRU-style label: 'normal', 'OR007@6', 'IR014', 'B021' (size in thousandths of an inch)."""
    if condition == 'healthy':
        return 'normal'
    kind = {'outer_race': 'OR', 'inner_race': 'IR', 'ball': 'B'}[condition]
    size = f'{int(round(diameter_m / INCH_M * 1000)):03d}'
    return kind + size + (f'@{clock:g}' if condition == 'outer_race' and clock is not None else '')


def simulate_recording(rig: RigFile, s: RecordSettings, rig_name: str = ''):
    """Simulate a constant-speed record of ``rig``; returns a
    :class:`bearing_bag.recordings.Recording`.

    Raises
    ------
    ValueError
        A setting that does not fit the rig (unknown load or stream, a defect that does not fit
        the bearing, a rate the model rate cannot be decimated to), naming it.
    """
    if s.bearing:
        rig = rig.simulating(s.bearing)
    setting = rig.load(s.load)
    motor_rpm = setting.motor_speed_rpm if s.motor_speed_rpm is None else float(s.motor_speed_rpm)
    radial = setting.radial_load_n if s.radial_load_n is None else float(s.radial_load_n)
    cfg = rig.config
    unknown = sorted(set(s.rates_hz) - {st.sensor_id for st in cfg.streams})
    if unknown:
        raise ValueError(f'rate for stream(s) {unknown}: rig {rig.name} has streams '
                         + ', '.join(st.sensor_id for st in cfg.streams))
    cfg = dataclasses.replace(
        cfg, seed=int(s.seed), sensor_noise=bool(s.sensor_noise),
        model_rate_hz=float(s.model_rate_hz or cfg.model_rate_hz),
        streams=tuple(
            dataclasses.replace(st, rate_hz=float(s.rates_hz.get(st.sensor_id, st.rate_hz)))
            for st in cfg.streams))
    chain = RigChain(cfg)
    bearing = load_bearing(rig.monitored.catalog, extra_catalog=s.catalog_file or None)
    clock = None
    if s.condition == 'outer_race':
        clock = rig.load_zone_clock if s.defect_clock is None else float(s.defect_clock)
    elif s.defect_clock is not None:
        raise ValueError('defect clock position is for the outer race only (condition '
                         f'{s.condition}: the inner race and the balls turn, so their defect has '
                         'no fixed position)')
    if s.defect_track_offset_m is not None and s.condition != 'ball':
        raise ValueError('defect track offset is for a ball spall only (condition '
                         f'{s.condition}: a race spall lies on its raceway)')
    health = {'condition': s.condition,
              'defect_diameter_m': (rig.defect['diameter_m'] if s.defect_diameter_m is None
                                    else s.defect_diameter_m),
              'defect_depth_m': (rig.defect['depth_m'] if s.defect_depth_m is None
                                 else s.defect_depth_m),
              'defect_width_m': (rig.defect['width_m'] if s.defect_width_m is None
                                 else s.defect_width_m),
              'defect_angle_rad': (clock_to_angle_rad(clock, rig.load_zone_clock)
                                   if clock is not None else -math.pi / 2),
              'defect_track_offset_m': (rig.defect['track_offset_m']
                                        if s.defect_track_offset_m is None
                                        else s.defect_track_offset_m)}
    defect = health_defect(health, bearing)
    model = BearingModel(ModelConfig(bearing=bearing, radial_load_n=radial, defect=defect,
                                     mode=s.model_mode, integrator=s.integrator,
                                     output_rate_hz=cfg.model_rate_hz, seed=int(s.seed),
                                     **rig.mount()))
    w_shaft = rpm_to_rad_s(motor_rpm) / cfg.gearbox.motor_ratio
    n_settle = int(math.ceil(max(s.settle_s, 0.0) / cfg.block_duration_s - 1e-9))
    n_keep = int(math.ceil(s.duration_s / cfg.block_duration_s - 1e-9))
    if n_keep < 1:
        raise ValueError(f'duration {s.duration_s} s: give at least one block '
                         f'({cfg.block_duration_s} s)')
    sched = BlockSchedule(cfg.block_duration_s, chain.lookahead_s,
                          {st.sensor_id: st.rate_hz for st in cfg.streams},
                          chain.n_stream, duration_s=(n_settle + n_keep) * cfg.block_duration_s)
    sched.start(0)
    track = ShaftSpeedTrack()          # constant speed: knots at the
                                       # start and beyond the last window
    track.add(0.0, w_shaft, rpm_to_rad_s(motor_rpm))
    track.add(sched.window(n_settle + n_keep)[1] + 1.0, w_shaft, rpm_to_rad_s(motor_rpm))
    parts = {st.sensor_id: [] for st in cfg.streams}
    while not sched.done:
        kt, kw, w = model_inputs(track, sched.window(sched.k), sched.lookahead_s, chain.n_model,
                                 cfg.model_rate_hz)
        out = chain.process(model.advance(chain.n_model, kt, kw).accel_m_s2, w)
        if sched.k >= n_settle:
            for sid, x in out.items():
                parts[sid].append(x)
        sched.advance()
    streams = [Stream(st.sensor_id, st.frame_id, list(st.channel_names), st.channel_axes,
                      float(st.rate_hz),
                      np.concatenate(parts[st.sensor_id], axis=1).astype(np.float64))
               for st in cfg.streams]
    label = fault_label(s.condition, health['defect_diameter_m'], clock)
    on_monitored = [c for c, b in rig.channel_bearings().items() if b == rig.monitored.catalog]
    prov = {'dataset': 'simulated by bearing_sim simulate_record', 'rig': rig_name or rig.name,
            'rig_file': rig.source, 'fault_label': label, 'condition': s.condition,
            'load': setting.name,
            'motor_speed_rpm': repr(motor_rpm), 'radial_load_n': repr(radial),
            'defect_diameter_m': repr(float(health['defect_diameter_m'])) if defect else '0.0',
            'defect_depth_m': repr(float(health['defect_depth_m'])) if defect else '0.0',
            'defect_clock': '' if clock is None else f'{clock:g}',
            'defect_angle_rad': repr(float(health['defect_angle_rad'])) if defect else '',
            'defect_track_offset_m': (repr(float(defect.track_offset_m))
                                      if defect and defect.kind == 'ball' else ''),
            'defect_meets_races': ('' if defect is None
                                   else str(model.defect_meets_races).lower()),
            'seed': str(int(s.seed)), 'model_mode': s.model_mode, 'integrator': s.integrator,
            'model_rate_hz': repr(float(cfg.model_rate_hz)),
            'settle_s': repr(n_settle * cfg.block_duration_s),
            'fault_channel': on_monitored[0] if on_monitored else '',
            'fault_bearing': rig.monitored.name, 'units_in_source': 'm/s^2'}
    return Recording(streams, w_shaft, rig.monitored.catalog, s.condition,
                     float(health['defect_diameter_m']) if defect else 0.0, setting.name,
                     cfg.gearbox.shaft_names[cfg.gearbox.monitored_shaft], prov,
                     ratio_to_motor=1.0 / cfg.gearbox.motor_ratio,
                     channel_bearings=rig.channel_bearings())
