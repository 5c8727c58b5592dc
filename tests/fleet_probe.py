"""Probe of the two-host test: a subscriber on the consumer's host.

    python fleet_probe.py BLOCKS TIMEOUT_S

Subscribes ``accel/triaxial``, ``accel/uniaxial`` and ``fault_detection`` (relative names, so
``-r __ns:=...`` style namespacing via ROS_NAMESPACE is not needed: the rig runs in the root
namespace of its own domain) and prints one line ``PROBE done {json}`` once both streams have
delivered their block ``BLOCKS - 1`` and a BPFO detection came, or ``PROBE timeout {json}``
after ``TIMEOUT_S`` seconds (exit code 1). The JSON holds the received first_sample_index
lists and the detections.
"""
import json
import sys
import time


def main() -> int:
    n_blocks, timeout_s = int(sys.argv[1]), float(sys.argv[2])
    import rclpy
    from rclpy.qos import QoSProfile

    from bearing_msgs.msg import AccelerometerBlock, FaultDetection
    rclpy.init()
    node = rclpy.create_node('fleet_probe')
    idx = {'triaxial': [], 'uniaxial': []}
    size = {}
    faults = []

    def on_block(sid):
        def cb(m):
            idx[sid].append(int(m.first_sample_index))
            size[sid] = int(m.num_samples)
        return cb
    for sid in idx:
        node.create_subscription(AccelerometerBlock, f'accel/{sid}', on_block(sid),
                                 QoSProfile(depth=200))
    node.create_subscription(FaultDetection, 'fault_detection',
                             lambda m: faults.append(
                                 (m.sensor_id, m.fault_type, bool(m.detected))),
                             QoSProfile(depth=200))
    print('PROBE listening', flush=True)

    def done():
        return (all(sid in size and (n_blocks - 1) * size[sid] in idx[sid] for sid in idx)
                and any(f == 'BPFO' and d for _, f, d in faults))
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and not done():
        rclpy.spin_once(node, timeout_sec=0.1)
    ok = done()
    report = {'indices': idx, 'num_samples': size,
              'bpfo_detected': sum(1 for _, f, d in faults if f == 'BPFO' and d),
              'detected_other': sorted({f for _, f, d in faults if d and f != 'BPFO'})}
    print(f'PROBE {"done" if ok else "timeout"} {json.dumps(report)}', flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
