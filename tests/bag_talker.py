"""Test publisher for the bag tests: N AccelerometerBlock messages whose content is a pure
function of the block index (see expected_block), at a given rate, once a subscriber matched.

Usage: python bag_talker.py N RATE_HZ [SAMPLES_PER_CHANNEL [HASH_FILE]]

The messages are serialized here and published as bytes; with HASH_FILE the sha256 of
every published payload is written there (one hex line each), so a test can check the
recorded bytes exactly (serialize_message leaves CDR padding bytes undefined, so
re-serializing is not a reference).
"""
import array
import hashlib
import sys
import time

import numpy as np


def expected_block(k: int, n: int):
    """The k-th block: 2 channels x n samples at 51.2 kHz; channel 0 = sample index, 1 = -k."""
    from bearing_msgs.msg import AccelerometerBlock
    m = AccelerometerBlock()
    first = k * n
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(round(first * 1e9 / 51200.0), 10**9)
    m.header.frame_id = 'housing'
    m.sensor_id = 'uniaxial'
    m.sample_rate_hz = 51200.0
    m.first_sample_index = first
    m.num_samples = n
    m.channel_names = ['a', 'b']
    m.channel_axes = ['+x', '+y']
    data = np.empty((2, n), np.float32)
    data[0] = np.arange(first, first + n) % 65536
    data[1] = -float(k)
    m.data = array.array('f', data.tobytes())
    return m


def main():
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from bearing_msgs.msg import AccelerometerBlock
    total, rate = int(sys.argv[1]), float(sys.argv[2])
    n = int(sys.argv[3]) if len(sys.argv) > 3 else 5120
    hash_file = open(sys.argv[4], 'w') if len(sys.argv) > 4 else None
    from rclpy.serialization import serialize_message
    rclpy.init()
    node = rclpy.create_node('bag_talker')
    pub = node.create_publisher(AccelerometerBlock, 'accel/uniaxial',
                                QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE))
    end = time.monotonic() + 30.0
    while pub.get_subscription_count() == 0 and time.monotonic() < end:
        time.sleep(0.05)
    time.sleep(0.5)         # let the match complete on both sides
    t0 = time.monotonic()
    try:
        for k in range(total):
            due = t0 + k / rate
            left = due - time.monotonic()
            while left > 0.0:       # one clock read per check: a negative sleep raises
                time.sleep(min(0.01, left + 1e-4))
                left = due - time.monotonic()
            data = serialize_message(expected_block(k, n))
            pub.publish(data)
            if hash_file:
                hash_file.write(hashlib.sha256(data).hexdigest() + '\n')
                hash_file.flush()
            if k == 0:
                print('first published', flush=True)
        print(f'published {total}', flush=True)
        time.sleep(1.0)      # reliable delivery of the last messages
    except KeyboardInterrupt:
        pass
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    main()
