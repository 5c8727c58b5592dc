"""A :class:`~bearing_diag.bag.recordings.Recording` as a bag with the simulation's topics.

Topics (as the rig publishes them, docs/architecture.md), absolute names as rosbag2 records:

* ``/accel/<sensor_id>``: bearing_msgs/AccelerometerBlock, blocks of ``block_duration_s``,
  planar float32 [m/s^2], ``header.stamp`` = time of the block's first sample,
  ``first_sample_index`` counted from the stream start (reliable, depth 50).
* ``/shaft_state``: bearing_msgs/ShaftState at every block start: constant speed [rad/s],
  zero acceleration, unwrapped angle = speed * t [rad] (reliable, depth 100).
* ``/bearing_health``: one bearing_msgs/BearingHealth at the start with the label
  (reliable, transient_local, depth 10).

Labels and provenance go to ``metadata.yaml`` ``custom_data`` and to an MCAP metadata
record ``bearing_rig``. Serialization is injected (``serialize(msg) -> bytes``, e.g.
``rclpy.serialization.serialize_message``) so this module has no rclpy import.
"""

from __future__ import annotations

import array
import heapq
from typing import Callable, Iterator, Tuple

import numpy as np

from .qos import make_profile
from .recordings import Recording, block_bounds
from .writer import BagWriter

ACCEL_QOS = make_profile(depth=50)
SHAFT_QOS = make_profile(depth=100)
HEALTH_QOS = make_profile(depth=10, durability='transient_local')


def _stamp(msg, t_ns: int) -> None:
    msg.header.stamp.sec = int(t_ns // 1_000_000_000)
    msg.header.stamp.nanosec = int(t_ns % 1_000_000_000)


def sample_time_ns(start_time_ns: int, index: int, sample_rate_hz: float) -> int:
    """Time of sample ``index`` of a stream started at ``start_time_ns`` [ns], rounded to ns."""
    return int(start_time_ns + round(index * 1e9 / sample_rate_hz))


def recording_messages(rec: Recording, block_duration_s: float = 0.1,
                       start_time_ns: int = 0) -> Iterator[Tuple[int, int, str, object]]:
    """The messages of a recording in time order: ``(t_ns, order, topic, msg)``."""
    from bearing_msgs.msg import AccelerometerBlock, BearingHealth, ShaftState

    health = BearingHealth()
    _stamp(health, start_time_ns)
    health.header.frame_id = rec.streams[0].frame_id
    health.bearing = rec.bearing
    health.condition = rec.condition
    health.defect_diameter_m = float(rec.defect_diameter_m)
    health.sensor_ids = [s.sensor_id for s in rec.streams]
    health.first_sample_indices = [0] * len(rec.streams)
    yield start_time_ns, 0, '/bearing_health', health

    def shaft_states():
        ref = rec.streams[0]
        for first, _ in block_bounds(ref.num_samples, ref.sample_rate_hz, block_duration_s):
            t_ns = sample_time_ns(start_time_ns, first, ref.sample_rate_hz)
            m = ShaftState()
            _stamp(m, t_ns)
            m.shaft_id = rec.shaft_id
            m.speed_rad_s = float(rec.shaft_speed_rad_s)
            m.acceleration_rad_s2 = 0.0
            m.angle_rad = float(rec.shaft_speed_rad_s * (t_ns - start_time_ns) * 1e-9)
            m.ratio_to_motor = float(rec.ratio_to_motor)
            m.motor_speed_rad_s = float(rec.shaft_speed_rad_s / rec.ratio_to_motor) \
                if rec.ratio_to_motor > 0 else 0.0
            yield t_ns, 1, '/shaft_state', m

    def blocks(stream):
        data32 = np.ascontiguousarray(stream.data_m_s2, dtype=np.float32)
        for first, n in block_bounds(stream.num_samples, stream.sample_rate_hz, block_duration_s):
            t_ns = sample_time_ns(start_time_ns, first, stream.sample_rate_hz)
            m = AccelerometerBlock()
            _stamp(m, t_ns)
            m.header.frame_id = stream.frame_id
            m.sensor_id = stream.sensor_id
            m.sample_rate_hz = float(stream.sample_rate_hz)
            m.first_sample_index = first
            m.num_samples = n
            m.channel_names = list(stream.channel_names)
            m.channel_axes = list(stream.channel_axes)
            m.data = array.array('f', np.ascontiguousarray(data32[:, first:first + n]).tobytes())
            yield t_ns, 2, '/' + stream.topic, m

    yield from heapq.merge(shaft_states(), *[blocks(s) for s in rec.streams],
                           key=lambda item: (item[0], item[1]))


def recording_to_bag(rec: Recording, bag_dir, serialize: Callable[[object], bytes],
                     block_duration_s: float = 0.1, start_time_ns: int = 0) -> BagWriter:
    """Write ``rec`` as a bag at ``bag_dir`` (see module doc); returns the closed writer."""
    custom = rec.custom_data()
    custom['block_duration_s'] = repr(float(block_duration_s))
    w = BagWriter(bag_dir, custom_data=custom, metadata_records={'bearing_rig': custom})
    w.add_topic('/bearing_health', 'bearing_msgs/msg/BearingHealth', [HEALTH_QOS])
    w.add_topic('/shaft_state', 'bearing_msgs/msg/ShaftState', [SHAFT_QOS])
    for s in rec.streams:
        w.add_topic('/' + s.topic, 'bearing_msgs/msg/AccelerometerBlock', [ACCEL_QOS])
    try:
        for t_ns, _, topic, msg in recording_messages(rec, block_duration_s, start_time_ns):
            w.write(topic, serialize(msg), t_ns)
    finally:
        w.close()
    return w
