"""Test publisher for the late-topic test: once the recorder is in the graph, topics
``late/t0 .. late/t{N-1}`` appear one after another, each publishing a counter
(std_msgs/UInt64, 0, 1, 2, ...) at RATE_HZ from the moment its publisher exists, with a
transient_local history of DEPTH messages (as a publisher that keeps its history offers).

Usage: python bag_late_talker.py N GAP_S RATE_HZ COUNT DEPTH

Prints one line per topic: ``appeared /late/t<i> at <epoch s>`` (the time base of the ROS log);
:func:`subscription_delays_s` reads them against the recorder's log.
"""
import re
import sys
import time


def subscription_delays_s(talker_output: str, recorder_output: str) -> dict:
    """Topic -> seconds from its appearance (this talker's output) to the recorder's
    'subscribed to' log line, for every late topic the recorder subscribed to."""
    appeared = {t: float(v) for t, v in re.findall(r'appeared (\S+) at ([\d.]+)', talker_output)}
    subscribed = {t: float(v) for v, t in
                  re.findall(r'\[(\d+\.\d+)\] \[recorder\]: subscribed to (/late/\S+)',
                             recorder_output)}
    return {t: subscribed[t] - appeared[t] for t in appeared if t in subscribed}


def main():
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import UInt64
    n, gap, rate, count, depth = (int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]),
                                  int(sys.argv[4]), int(sys.argv[5]))
    rclpy.init()
    node = rclpy.create_node('bag_late_talker')
    end = time.monotonic() + 60.0
    while 'recorder' not in node.get_node_names() and time.monotonic() < end:
        time.sleep(0.02)                 # the recorder's participant is known: what follows is
    time.sleep(0.5)                      # only the discovery of a new topic
    qos = QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pubs = []                            # (publisher, appear time, next counter)
    t_next_topic = time.monotonic()
    while len(pubs) < n or any(c < count for _, _, c in pubs):
        now = time.monotonic()
        if len(pubs) < n and now >= t_next_topic:
            pubs.append([node.create_publisher(UInt64, f'late/t{len(pubs)}', qos), now, 0])
            print(f'appeared /late/t{len(pubs) - 1} at {time.time():.6f}', flush=True)
            t_next_topic = now + gap
        for entry in pubs:
            pub, t0, c = entry
            while c < count and now >= t0 + c / rate:
                pub.publish(UInt64(data=c))
                c += 1
            entry[2] = c
        time.sleep(0.001)
    time.sleep(2.0)                      # reliable delivery of the last messages
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    main()
