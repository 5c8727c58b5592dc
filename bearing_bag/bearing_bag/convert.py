"""A :class:`~bearing_bag.recordings.Recording` as a bag with the simulation's topics.

Topics (as the rig publishes them, docs/architecture.md), absolute names as rosbag2 records:

* ``/accel/<sensor_id>``: bearing_msgs/AccelerometerBlock, blocks of ``block_duration_s``,
  planar float32 [m/s^2], ``header.stamp`` = time of the block's first sample,
  ``first_sample_index`` counted from the stream start.
* ``/shaft_state``: bearing_msgs/ShaftState at every block start: constant speed [rad/s],
  zero acceleration, unwrapped angle = speed * t [rad].
* ``/bearing_health``: one bearing_msgs/BearingHealth at the start with the label.

Offered QoS per topic: what rosbag2 records from the rig's publisher of that topic
(reliable; ``/bearing_health`` transient_local; history unknown, depth 0 and infinite
durations, as the graph reports them). Time: the first sample is at ``start_time_ns``:
given, else the recording's date (CWRU/MFPT: the MAT-file header's "Created on"; CSV/WAV:
the YAML ``start_time``), else :data:`DEFAULT_START_TIME_NS` (2000-01-01T00:00:00Z);
header stamps and log times are equal.

A recording with a speed channel (``Recording.speed_profile``) gets ``/shaft_state`` from
it every ``SPEED_STATE_PERIOD_S`` (measured speed, its gradient, angle = its integral)
instead of the constant speed; one with a tachometer channel (``Recording.tach_pulses_s``)
gets ``/tachometer`` (bearing_msgs/Tachometer, one message per block with the pulses in
that block) and no ``/shaft_state``, so the diagnostic node takes the speed from the pulses.

Labels and provenance go to ``metadata.yaml`` ``custom_data`` and to an MCAP metadata
record ``bearing_rig``.

CDR serialization: rosbags' serializer on the installed ``bearing_msgs`` definitions (the
same ``.msg`` text as the bag's schema). It writes zero padding, so a conversion is
byte-for-byte reproducible and the payloads equal what DDS delivers to a recorder;
``rclpy.serialization.serialize_message`` leaves CDR padding bytes uninitialised (the
bytes differ from run to run). No rclpy import.
"""

from __future__ import annotations

import heapq
from functools import lru_cache
from typing import Iterator, Optional, Tuple

import numpy as np

from .qos import offered_profile
from .recordings import Recording, block_bounds
from .schema import SEPARATOR, msg_definition
from .writer import BagWriter

MSG_TYPES = ('bearing_msgs/msg/AccelerometerBlock', 'bearing_msgs/msg/ShaftState',
             'bearing_msgs/msg/BearingHealth', 'bearing_msgs/msg/Tachometer')

# The offered QoS a recording of the rig's publishers holds (docs/architecture.md: all
# reliable, bearing_health latched), as rosbag2 records it from the graph.
ACCEL_QOS = offered_profile()
SHAFT_QOS = offered_profile()
HEALTH_QOS = offered_profile(durability='transient_local')

# Start of a converted recording whose source gives no date (e.g. CSV/WAV without
# start_time):
# 2000-01-01T00:00:00Z [ns since the Unix epoch]. Not 0: ROS reads time 0 as "not set",
# and Foxglove would show 1970-01-01.
DEFAULT_START_TIME_NS = 946_684_800 * 1_000_000_000


@lru_cache(maxsize=None)
def typestore():
    """A rosbags type store with ROS 2 Jazzy's types and the installed bearing_msgs."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    ts = get_typestore(Stores.ROS2_JAZZY)
    for name in MSG_TYPES:
        ts.register(get_types_from_msg(msg_definition(name).split(SEPARATOR)[0], name))
    return ts


def _header(ts, t_ns: int, frame_id: str):
    sec, nsec = divmod(int(t_ns), 1_000_000_000)
    return ts.types['std_msgs/msg/Header'](ts.types['builtin_interfaces/msg/Time'](sec, nsec),
                                           frame_id)


def sample_time_ns(start_time_ns: int, index: int, sample_rate_hz: float) -> int:
    """Time of sample ``index`` of a stream started at ``start_time_ns`` [ns], rounded to ns."""
    return int(start_time_ns + round(index * 1e9 / sample_rate_hz))


def recording_messages(rec: Recording, block_duration_s: float = 0.1,
                       start_time_ns: Optional[int] = None) -> Iterator[
                           Tuple[int, int, str, bytes]]:
    """The serialized messages of a recording in time order: ``(t_ns, order, topic, cdr)``.

    ``start_time_ns``: see :func:`start_time_of`.
    """
    start_time_ns = start_time_of(rec, start_time_ns)
    ts = typestore()
    Block = ts.types['bearing_msgs/msg/AccelerometerBlock']
    Shaft = ts.types['bearing_msgs/msg/ShaftState']
    Health = ts.types['bearing_msgs/msg/BearingHealth']
    def ser(msg, typename):
        return bytes(ts.serialize_cdr(msg, typename))

    health = Health(_header(ts, start_time_ns, rec.streams[0].frame_id), rec.bearing,
                    rec.condition, float(rec.defect_diameter_m), 0.0, 0.0, 0.0,
                    [s.sensor_id for s in rec.streams],
                    np.zeros(len(rec.streams), dtype=np.uint64))
    yield start_time_ns, 0, '/bearing_health', ser(health, Health.__msgtype__)

    def shaft_states():
        if rec.speed_profile is not None:
            yield from _profile_states(ts, Shaft, ser, rec, start_time_ns)
            return
        ref = rec.streams[0]
        motor = rec.shaft_speed_rad_s / rec.ratio_to_motor if rec.ratio_to_motor > 0 else 0.0
        for first, _ in block_bounds(ref.num_samples, ref.sample_rate_hz, block_duration_s):
            t_ns = sample_time_ns(start_time_ns, first, ref.sample_rate_hz)
            m = Shaft(_header(ts, t_ns, rec.shaft_id), rec.shaft_id, float(rec.shaft_speed_rad_s),
                      0.0, float(rec.shaft_speed_rad_s * (t_ns - start_time_ns) * 1e-9),
                      float(motor), float(rec.ratio_to_motor))
            yield t_ns, 1, '/shaft_state', ser(m, Shaft.__msgtype__)

    def blocks(stream):
        data32 = np.ascontiguousarray(stream.data_m_s2, dtype=np.float32)
        for first, n in block_bounds(stream.num_samples, stream.sample_rate_hz, block_duration_s):
            t_ns = sample_time_ns(start_time_ns, first, stream.sample_rate_hz)
            m = Block(_header(ts, t_ns, stream.frame_id), stream.sensor_id,
                      float(stream.sample_rate_hz), first, n, list(stream.channel_names),
                      list(stream.channel_axes), data32[:, first:first + n].ravel())
            yield t_ns, 2, '/' + stream.topic, ser(m, Block.__msgtype__)

    speed = _tach_messages(ts, ser, rec, block_duration_s, start_time_ns) \
        if rec.tach_pulses_s is not None else shaft_states()
    yield from heapq.merge(speed, *[blocks(s) for s in rec.streams],
                           key=lambda item: (item[0], item[1]))


#: Period of the shaft_state messages written from a speed channel [s] (the rig's 200 Hz).
SPEED_STATE_PERIOD_S = 0.005


def _profile_states(ts, Shaft, ser, rec: Recording, start_time_ns: int):
    """shaft_state from a measured speed: every SPEED_STATE_PERIOD_S, angle = trapezoidal
    integral of the speed from the first sample."""
    t, w = rec.speed_profile
    ang = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t))])
    acc = np.gradient(w, t) if w.size > 1 else np.zeros_like(w)
    step = max(1, int(round(SPEED_STATE_PERIOD_S / (t[1] - t[0])))) if t.size > 1 else 1
    for k in range(0, t.size, step):
        t_ns = start_time_ns + int(round(t[k] * 1e9))
        motor = w[k] / rec.ratio_to_motor if rec.ratio_to_motor > 0 else 0.0
        m = Shaft(_header(ts, t_ns, rec.shaft_id), rec.shaft_id, float(w[k]), float(acc[k]),
                  float(ang[k]), float(motor), float(rec.ratio_to_motor))
        yield t_ns, 1, '/shaft_state', ser(m, Shaft.__msgtype__)


def _tach_messages(ts, ser, rec: Recording, block_duration_s: float, start_time_ns: int):
    """One Tachometer message per block: header.stamp = block start, the block's pulses."""
    Tach = ts.types['bearing_msgs/msg/Tachometer']
    ref = rec.streams[0]
    p = np.asarray(rec.tach_pulses_s, dtype=np.float64)
    for first, n in block_bounds(ref.num_samples, ref.sample_rate_hz, block_duration_s):
        t0, t1 = first / ref.sample_rate_hz, (first + n) / ref.sample_rate_hz
        i0, i1 = np.searchsorted(p, [t0, t1], side='left')
        t_ns = sample_time_ns(start_time_ns, first, ref.sample_rate_hz)
        t_ref = (t_ns - start_time_ns) * 1e-9
        m = Tach(_header(ts, t_ns, rec.shaft_id), rec.shaft_id, int(rec.pulses_per_revolution),
                 int(i0), np.ascontiguousarray(np.maximum(p[i0:i1] - t_ref, 0.0)))
        yield t_ns, 1, '/tachometer', ser(m, Tach.__msgtype__)


def start_time_of(rec: Recording, start_time_ns: Optional[int] = None) -> int:
    """Time of the first sample [ns]: given, else the recording's own, else the default."""
    if start_time_ns is not None:
        return int(start_time_ns)
    return DEFAULT_START_TIME_NS if rec.start_time_ns is None else int(rec.start_time_ns)


def recording_to_bag(rec: Recording, bag_dir, block_duration_s: float = 0.1,
                     start_time_ns: Optional[int] = None) -> BagWriter:
    """Write ``rec`` as a bag at ``bag_dir`` (see module doc); returns the closed writer.

    ``start_time_ns``: time of the first sample [ns since the epoch]; None = the
    recording's date (:attr:`Recording.start_time_ns`) or :data:`DEFAULT_START_TIME_NS`.
    """
    start_time_ns = start_time_of(rec, start_time_ns)
    custom = rec.custom_data()
    custom['block_duration_s'] = repr(float(block_duration_s))
    w = BagWriter(bag_dir, custom_data=custom, metadata_records={'bearing_rig': custom})
    w.add_topic('/bearing_health', 'bearing_msgs/msg/BearingHealth', [HEALTH_QOS])
    if rec.tach_pulses_s is not None:
        w.add_topic('/tachometer', 'bearing_msgs/msg/Tachometer', [SHAFT_QOS])
    else:
        w.add_topic('/shaft_state', 'bearing_msgs/msg/ShaftState', [SHAFT_QOS])
    for s in rec.streams:
        w.add_topic('/' + s.topic, 'bearing_msgs/msg/AccelerometerBlock', [ACCEL_QOS])
    try:
        for t_ns, _, topic, data in recording_messages(rec, block_duration_s, start_time_ns):
            w.write(topic, data, t_ns)
    finally:
        w.close()
    return w
