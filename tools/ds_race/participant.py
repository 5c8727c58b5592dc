"""One participant of the discovery-race reproducer (tools/ds_race/run.py).

    python participant.py NAME [--pub TOPIC]... [--sub TOPIC]...

Creates node NAME with a std_msgs/String publisher or subscription per topic, prints
``READY`` once they exist and ``MATCH <pub|sub> <topic> <count>`` on each change of this
side's matched count (the rmw's matched events: discovery reached this process), and runs
until SIGINT or SIGTERM.
"""
import argparse
import signal
import sys


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument('name')
    ap.add_argument('--pub', action='append', default=[])
    ap.add_argument('--sub', action='append', default=[])
    a = ap.parse_args()
    import rclpy
    from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
    from std_msgs.msg import String
    rclpy.init()
    node = rclpy.create_node(a.name)

    def log(kind, topic):
        return lambda info: print(f'MATCH {kind} {topic} {info.current_count}', flush=True)
    keep = [node.create_publisher(String, t, 10,
                                  event_callbacks=PublisherEventCallbacks(matched=log('pub', t)))
            for t in a.pub]
    keep += [node.create_subscription(String, t, lambda m: None, 10,
                                      event_callbacks=SubscriptionEventCallbacks(
                                          matched=log('sub', t)))
             for t in a.sub]
    print(f'READY {len(keep)}', flush=True)
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    try:
        while not stop:
            rclpy.spin_once(node, timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
