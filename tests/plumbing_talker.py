"""A minimal publisher process for the plumbing test: publishes AccelerometerBlock
messages whose content is a pure function of the block index (see test_plumbing.py)."""
import array
import sys

import numpy as np
import rclpy
from rclpy.executors import ExternalShutdownException

from bearing_msgs.msg import AccelerometerBlock

FS = 25600.0
N = 2560


def block(k: int) -> AccelerometerBlock:
    m = AccelerometerBlock()
    m.header.frame_id = 'housing_triaxial'
    t = k * N / FS
    m.header.stamp.sec = int(t)
    m.header.stamp.nanosec = int(round((t - int(t)) * 1e9))
    m.sensor_id = 'triaxial'
    m.sample_rate_hz = FS
    m.first_sample_index = k * N
    m.num_samples = N
    m.channel_names = ['x', 'y', 'z']
    m.channel_axes = ['+x', '+y', '+z']
    i = np.arange(k * N, (k + 1) * N)
    data = np.stack([np.sin(2 * np.pi * 100.0 * i / FS), 0.5 * np.ones(N),
                     i % 7]).astype(np.float32)
    m.data = array.array('f', data.tobytes())
    return m


def main():
    rclpy.init()
    node = rclpy.create_node('plumbing_talker')
    pub = node.create_publisher(AccelerometerBlock, 'accel/triaxial', 10)
    state = {'k': 0}

    def tick():
        pub.publish(block(state['k']))
        state['k'] += 1

    node.create_timer(0.05, tick)
    print('talker up', flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
