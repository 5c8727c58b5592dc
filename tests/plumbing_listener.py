"""Listener of the isolation test's positive control: exits 0 after hearing 3
AccelerometerBlock messages on accel/triaxial (printing 'heard 3'), 1 after TIMEOUT_S."""
import sys
import time

import rclpy

from bearing_msgs.msg import AccelerometerBlock


def main():
    timeout = float(sys.argv[1]) if len(sys.argv) > 1 else 30.0
    rclpy.init()
    node = rclpy.create_node('plumbing_listener')
    got = []
    node.create_subscription(AccelerometerBlock, 'accel/triaxial', got.append, 10)
    end = time.monotonic() + timeout
    while len(got) < 3 and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    print(f'heard {len(got)}', flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0 if len(got) >= 3 else 1


if __name__ == '__main__':
    sys.exit(main())
