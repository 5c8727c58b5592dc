"""Test publisher for the recorder's loss test: the burst a long-window diagnostic node sends.

Per window and channel, one after the other on four reliable depth-10 topics of one node:
``spectrum`` (512 KiB + header, larger than Fast DDS's default 512 KiB shared-memory
segment), ``envelope_spectrum`` (64 KiB), ``order_spectrum`` (8.7 KiB),
``envelope_order_spectrum`` (4.4 KiB); two channels per window. Message sizes are those of
``/table/*`` in the demo (window 5.12 s at 51.2 kHz). Once every topic has a subscriber it
sends BURSTS windows PERIOD_S apart, waits LINGER_S and exits, as the demo stops the
producers right after the last window.

Usage: python bag_burst_talker.py BURSTS PERIOD_S LINGER_S
"""
import array
import sys
import time

# values per spectrum: (topic, number of float32 bins)
TOPICS = (('spectrum', 131072 + 1), ('envelope_spectrum', 16385),
          ('order_spectrum', 2185), ('envelope_order_spectrum', 1093))
CHANNELS = ('x', 'y')


def main():
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.serialization import serialize_message

    from bearing_msgs.msg import Spectrum
    bursts, period_s, linger_s = int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3])
    rclpy.init()
    node = rclpy.create_node('burst_talker')
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    pubs = {t: node.create_publisher(Spectrum, t, qos) for t, _ in TOPICS}
    end = time.monotonic() + 30.0
    while any(p.get_subscription_count() == 0 for p in pubs.values()) and time.monotonic() < end:
        time.sleep(0.05)
    time.sleep(0.5)          # let the match complete on both sides
    for k in range(bursts):
        for ch in CHANNELS:
            for topic, n in TOPICS:
                m = Spectrum(sensor_id='uniaxial', channel_name=ch)
                m.header.stamp.sec = k
                m.values = array.array('f', bytes(4 * n))
                pubs[topic].publish(serialize_message(m))
        time.sleep(period_s)
    print(f'published {bursts * len(CHANNELS)} per topic', flush=True)
    time.sleep(linger_s)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    main()
