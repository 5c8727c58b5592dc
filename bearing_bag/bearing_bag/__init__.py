"""rosbag2-compatible MCAP bags: writing, reading, repair and converters of real recordings.

The library modules (writer, reader, metadata, qos, schema, repair, convert, recordings)
import no rclpy; the executables ``recorder``, ``player``, ``bag_convert`` and
``bag_repair`` are thin ROS shells around them.

A bag is what ``ros2 bag record -s mcap`` writes in ROS 2 Jazzy: a folder with
``metadata.yaml`` (version 9) and ``<name>_<i>.mcap`` files (profile ``ros2``, ``ros2msg``
schemas with dependencies, ``cdr`` messages, channel metadata ``offered_qos_profiles`` and
``topic_type_hash``, zstd chunks).
"""


from .errors import BagError

__all__ = ['BagError']
