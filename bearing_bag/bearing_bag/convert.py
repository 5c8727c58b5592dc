"""A :class:`~bearing_bag.recordings.Recording` as a bag with the simulation's topics.

Topics (as the rig publishes them, docs/architecture.md), absolute names as rosbag2 records:

* ``/accel/<sensor_id>``: bearing_msgs/AccelerometerBlock, blocks of ``block_duration_s``,
  planar float32 [m/s^2], ``header.stamp`` = time of the block's first sample,
  ``first_sample_index`` counted from the stream start (reliable, depth 50).
* ``/shaft_state``: bearing_msgs/ShaftState at every block start: constant speed [rad/s],
  zero acceleration, unwrapped angle = speed * t [rad] (reliable, depth 100).
* ``/bearing_health``: one bearing_msgs/BearingHealth at the start with the label
  (reliable, transient_local, depth 10).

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
from typing import Iterator, Tuple

import numpy as np

from .qos import make_profile
from .recordings import Recording, block_bounds
from .schema import SEPARATOR, msg_definition
from .writer import BagWriter

MSG_TYPES = ('bearing_msgs/msg/AccelerometerBlock', 'bearing_msgs/msg/ShaftState',
             'bearing_msgs/msg/BearingHealth')

ACCEL_QOS = make_profile(depth=50)
SHAFT_QOS = make_profile(depth=100)
HEALTH_QOS = make_profile(depth=10, durability='transient_local')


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
                       start_time_ns: int = 0) -> Iterator[Tuple[int, int, str, bytes]]:
    """The serialized messages of a recording in time order: ``(t_ns, order, topic, cdr)``."""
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

    yield from heapq.merge(shaft_states(), *[blocks(s) for s in rec.streams],
                           key=lambda item: (item[0], item[1]))


def recording_to_bag(rec: Recording, bag_dir, block_duration_s: float = 0.1,
                     start_time_ns: int = 0) -> BagWriter:
    """Write ``rec`` as a bag at ``bag_dir`` (see module doc); returns the closed writer."""
    custom = rec.custom_data()
    custom['block_duration_s'] = repr(float(block_duration_s))
    w = BagWriter(bag_dir, custom_data=custom, metadata_records={'bearing_rig': custom})
    w.add_topic('/bearing_health', 'bearing_msgs/msg/BearingHealth', [HEALTH_QOS])
    w.add_topic('/shaft_state', 'bearing_msgs/msg/ShaftState', [SHAFT_QOS])
    for s in rec.streams:
        w.add_topic('/' + s.topic, 'bearing_msgs/msg/AccelerometerBlock', [ACCEL_QOS])
    try:
        for t_ns, _, topic, data in recording_messages(rec, block_duration_s, start_time_ns):
            w.write(topic, data, t_ns)
    finally:
        w.close()
    return w
