"""The simulated rig without ROS: what the ``simulation`` node computes, from its parameters.

:class:`RigEmulator` is built from the node's parameter values
(:data:`~bearing_sim.parameters.SIMULATION`) and the rig file they start from: the monitored
bearing and its health (:mod:`bearing_sim.health`), the rig's signal chain
(:class:`~bearing_sim.rig.chain.RigChain`), the bearing model (:mod:`bearing_sim.model`), the
block timing (:class:`~bearing_sim.rig.stream.BlockSchedule`) and the received shaft speed
(:class:`~bearing_sim.rig.speed_track.ShaftSpeedTrack`). The node feeds it shaft states and
health parameter changes, asks it for each due block and publishes what it answers; when a
block is due is :mod:`bearing_sim.pacing`'s, whether the stream keeps up
:mod:`bearing_sim.timing`'s.

The parameter values come from
:func:`~bearing_sim.parameters.declare_rig_parameters`: the rig file's fields, overridden by
the parameters given explicitly (:func:`~bearing_sim.parameters.overridden`).
"""

from __future__ import annotations

import math
from typing import Iterable, Mapping, Optional, Tuple

import numpy as np

from bearing_common.errors import ParameterError
from bearing_common.node import bearing_parameter

from .health import HEALTH_PARAMS, health_defect, updated_health
from .model import BearingModel, ModelConfig
from .parameters import parameter_of, rig_config
from .rig.chain import RigChain
from .rig.errors import RigConfigError
from .rig.rig_file import RigFile
from .rig.speed_track import ShaftSpeedTrack
from .rig.stream import BlockSchedule, model_inputs, window_knots

__all__ = ['RigEmulator']


class RigEmulator:
    """The simulated rig of one ``simulation`` node (see module doc).

    Parameters
    ----------
    p : mapping
        The node's parameter values by name.
    rig : RigFile
        The rig file they start from.
    given : iterable of str
        The parameters that override the rig file's fields
        (:func:`~bearing_sim.parameters.overridden`).

    Raises
    ------
    ParameterError
        Naming the parameter: an unknown bearing, a rig configuration field, a defect that does
        not fit the bearing, a bad model parameter.
    """

    def __init__(self, p: Mapping, rig: RigFile, given: Iterable[str] = ()):
        self.p = dict(p)
        self.rig = rig
        self.given = list(given)
        self.bearing_data = bearing_parameter(p['bearing'], p['catalog_file'])
        self.health = {k: p[k] for k in HEALTH_PARAMS}
        try:        # the library names the invalid field; it maps 1:1 to a parameter of the node
            self.chain = RigChain(rig_config(p, rig, self.given))
        except RigConfigError as exc:
            raise ParameterError(f'parameter {parameter_of(exc.field)}: {exc.reason}') from None
        self.gearbox = self.chain.cfg.gearbox
        self.streams = self.chain.cfg.streams
        try:
            self._defect = health_defect(self.health, self.bearing_data)
        except ValueError as exc:
            raise ParameterError(str(exc)) from None
        self.model_cfg = dict(bearing=self.bearing_data, radial_load_n=p['radial_load_n'],
                              mode=p['model_mode'], integrator=p['integrator'],
                              output_rate_hz=p['model_rate_hz'], seed=p['seed'],
                              cage_slip=p['cage_slip'], **rig.mount())
        try:
            self.model = BearingModel(ModelConfig(defect=self._defect, **self.model_cfg))
        except ValueError as exc:
            raise ParameterError(f'bearing model parameters: {exc}') from None
        self.sched = BlockSchedule(p['block_duration_s'], self.chain.lookahead_s,
                                   {s.sensor_id: s.rate_hz for s in self.streams},
                                   self.chain.n_stream, duration_s=p['duration_s'],
                                   timeout_s=p['shaft_state_timeout_s'])
        self.track = ShaftSpeedTrack()   # knots in stream time (s since the stream start)
        self.pending_health = None       # (health, defect, request stream time [s])
        self._begun = False              # block sched.k has begun (its health is settled)
        self._parts = []                 # its model samples integrated ahead (precompute)

    def warm_up(self) -> None:
        """One throw-away block through a scratch model and chain: JIT compilation and first-call
        costs are paid before the stream starts, not by its first blocks."""
        w = 2 * math.pi * 10.0
        n = self.chain.n_model
        blk = BearingModel(ModelConfig(defect=self._defect, **self.model_cfg)).advance(n, [0.0],
                                                                                     [w])
        RigChain(self.chain.cfg).process(blk.accel_m_s2, np.full(n, w))

    def describe(self, fast: bool) -> str:
        """The node's start-up line: the rig, what overrides it, the model and the streams."""
        p = self.p
        rig = self.rig
        given = self.given
        return (f'rig {rig.name} ({rig.source}), load {rig.load(p["load"]).name!r}; '
                + (f'overridden by parameters: {", ".join(given)}; ' if given else '')
                + f'{p["bearing"]} {p["model_mode"]} model at {p["model_rate_hz"]:g} Hz, '
                f'condition {self.health["condition"]}; '
                'streams: ' + ', '.join(f'accel/{s.sensor_id} {len(s.channel_names)} ch at '
                                        f'{s.rate_hz:g} Hz ({s.sensor_model})'
                                        for s in self.streams)
                + f'; blocks of {p["block_duration_s"]:g} s; gear teeth '
                f'{list(self.gearbox.teeth)}; '
                + ('fast /clock mode' if fast else 'real-time pacing')
                + '; DAQ filter delay compensated '
                f'({self.chain.lookahead_s * 1e3:.2f} ms lookahead)')

    def diverged_text(self, exc) -> str:
        """The message for a :class:`~bearing_sim.model.ModelDivergedError` in the stream (of
        block ``exc.block`` when set, :class:`~bearing_sim.overlap.ModelOverlap`'s; else of the
        block being computed)."""
        return (f'bearing model diverged at block {getattr(exc, "block", self.sched.k)}: {exc}; '
                'nothing of that block was published. Lower defect_depth_m or radial_load_n, or '
                'use model_mode reduced')

    def check_ratio(self, ratio_to_motor: float) -> None:
        """A shaft state's motor/shaft ratio against the rig's gearbox.

        Raises
        ------
        ParameterError
            When they differ: speed_profile runs another gearbox.
        """
        mismatch = self.gearbox.ratio_mismatch(ratio_to_motor)
        if mismatch:
            raise ParameterError(f'parameter gear_teeth: {mismatch}; give speed_profile and '
                                 'simulation the same rig and gear_teeth (config/rig.yaml sets '
                                 'both)')

    # -- health ------------------------------------------------------------------------------
    def request_health(self, changes: Iterable[Tuple[str, object]],
                       now_ns: int) -> Optional[float]:
        """Health parameter changes ``(name, value)`` requested at node-clock time ``now_ns``.

        Before the stream starts they apply at once (block 0 starts with them); after, the
        switch is pending until the first block boundary after the request (on top of a switch
        still pending).

        Returns
        -------
        float or None
            The request's stream time [s]; None when applied at once.

        Raises
        ------
        ValueError
            An invalid value or a defect that does not fit the bearing, naming the parameter.
        """
        new = updated_health(
            self.pending_health[0] if self.pending_health is not None else self.health, changes)
        defect = health_defect(new, self.bearing_data)
        if not self.sched.started:
            self.health = new
            self.model.set_defect(defect)
            return None
        request_s = self.sched.stream_time_s(now_ns)
        self.pending_health = (new, defect, request_s)
        return request_s

    def take_health_switch(self) -> bool:
        """Whether a pending health switch takes effect with the next block (``sched.k``); it
        becomes :attr:`health` if so. Once per block, before any of its model samples: the
        first call for a block decides, later ones answer False."""
        if self._begun:
            return False
        self._begun = True
        if (self.pending_health is None
                or not self.sched.switch_effective(self.sched.k, self.pending_health[2])):
            return False
        self.health, defect, _ = self.pending_health
        self.pending_health = None
        self.model.set_defect(defect)
        return True

    # -- blocks ------------------------------------------------------------------------------
    def precompute(self) -> bool:
        """Real time: integrate the bearing model over the part of the next block's model
        window that the received shaft states already cover.

        A block is due only once the clock passes its end, but its speed arrives during it
        (a state every 20 ms by default); the model's samples up to the last state are
        integrated as the states come, so that when the block is due only the rest of the
        model and the chain remain. The samples are those one call over the whole window gives,
        bit for bit (:meth:`~bearing_sim.model.BearingModel.samples_covered`).

        Returns
        -------
        bool
            Whether a pending health switch took effect with this block (publish it).

        Raises
        ------
        bearing_sim.model.ModelDivergedError
        """
        sched, track = self.sched, self.track
        if not sched.started or sched.done:
            return False
        a, b = sched.window(sched.k)
        t = track.last_time_s
        if not (a < t < b) or track.t[0] > a:
            return False                  # nothing of the window yet, or all of it (compute)
        switched = self.take_health_switch()
        kt, kw = window_knots(track, (a, t), sched.lookahead_s)
        n_model = self.chain.n_model
        end = min(self.model.samples_covered(kt), (sched.k + 1) * n_model - 1)
        n = end - self.model.sample_index
        if n > 0:
            self._parts.append(self.model.advance(n, kt, kw).accel_m_s2)
        return switched

    def model_window(self) -> Tuple[np.ndarray, np.ndarray, int, np.ndarray]:
        """What the model and the chain take for the rest of the next block (``sched.k``): its
        speed knots and sample counts. It reads the received speed and the model's position, and
        touches neither; the block's health switch is the caller's to take before the block's
        model runs (:meth:`take_health_switch`; :meth:`compute` does).

        Returns
        -------
        knot_times_s, knot_speeds_rad_s : ndarray
            The model's speed knots over the window (model time [s], [rad/s]).
        n_samples : int
            The model samples of the window not integrated yet (ahead, :meth:`precompute`).
        speed_rad_s : ndarray
            Shaft speed at each model sample of the whole window [rad/s] (the chain's).
        """
        kt, kw, w = model_inputs(self.track, self.sched.window(self.sched.k),
                                 self.sched.lookahead_s, self.chain.n_model,
                                 self.p['model_rate_hz'])
        rest = (self.sched.k + 1) * self.chain.n_model - self.model.sample_index
        return kt, kw, rest, w

    def compute(self) -> dict:
        """The samples of the next block (``sched.k``) by sensor id [m/s^2], channels x samples:
        the rest of its model window (after :meth:`precompute`) and the chain. A health switch
        due at the block takes effect first (:meth:`take_health_switch`; call that before to
        learn whether it did).

        Raises
        ------
        bearing_sim.model.ModelDivergedError
        """
        self.take_health_switch()
        kt, kw, rest, w = self.model_window()
        accel = self.model.advance(rest, kt, kw).accel_m_s2
        if self._parts:
            accel = np.concatenate(self._parts + [accel])
        return self.chain.process(accel, w)

    def advance(self) -> None:
        """The next block was published: on to the one after, dropping speed knots before it."""
        self.sched.advance()
        self.track.prune_before(self.sched.window(self.sched.k)[0])
        self._begun = False
        self._parts = []
