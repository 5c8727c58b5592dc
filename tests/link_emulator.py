"""A lossy, delayed Ethernet link between two network namespaces, in user space.

    python link_emulator.py NETNS_A IF_A NETNS_B IF_B DELAY_S LOSS SEED

What ``tc qdisc add dev X root netem delay D loss L`` does on both ends of a veth pair, for
kernels built without ``sch_netem``: two TAP devices (IF_A moved into NETNS_A, IF_B into
NETNS_B) joined by this process, which forwards every Ethernet frame to the other side
after DELAY_S seconds and drops each frame, independently in both directions, with
probability LOSS (seeded, so a run can be repeated). Frames keep their order (constant
delay). Prints ``ready`` once both devices are in place; stops on SIGINT/SIGTERM (the
devices disappear with it). Prints ``forwarded N dropped M`` per direction at the end.
"""
import fcntl
import os
import random
import select
import signal
import struct
import subprocess
import sys
import time
from collections import deque

TUNSETIFF = 0x400454CA
IFF_TAP, IFF_NO_PI = 0x0002, 0x1000


def open_tap(name: str) -> int:
    fd = os.open('/dev/net/tun', os.O_RDWR | os.O_NONBLOCK)
    fcntl.ioctl(fd, TUNSETIFF, struct.pack('16sH', name.encode(), IFF_TAP | IFF_NO_PI))
    return fd


def main() -> int:
    ns_a, if_a, ns_b, if_b = sys.argv[1:5]
    delay_s, loss, seed = float(sys.argv[5]), float(sys.argv[6]), int(sys.argv[7])
    fds = {}
    for ns, name in ((ns_a, if_a), (ns_b, if_b)):
        fds[name] = open_tap(name)
        subprocess.run(['ip', 'link', 'set', name, 'netns', ns], check=True)
    for name in (if_a, if_b):       # room for a burst, as a wire's far end has
        subprocess.run(['ip', '-n', ns_a if name == if_a else ns_b, 'link', 'set', name,
                        'txqueuelen', '10000'],
                       check=True)
    # The wire must not wait for the CPU behind the rigs it connects (a starved relay would
    # add delay and loss beyond DELAY_S and LOSS): real-time priority; it sleeps in select().
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(10))
    except (PermissionError, AttributeError, OSError) as exc:
        print(f'note: no real-time priority ({exc}); delay and loss may exceed the settings '
              'under load', flush=True)
    other = {fds[if_a]: fds[if_b], fds[if_b]: fds[if_a]}
    queues = {fds[if_a]: deque(), fds[if_b]: deque()}      # frames to write to
                                                           # that fd: (due, frame)
    stats = {if_a: [0, 0], if_b: [0, 0]}                    # per source: forwarded, dropped
    names = {v: k for k, v in fds.items()}
    rng = random.Random(seed)
    stop = []
    signal.signal(signal.SIGINT, lambda *a: stop.append(1))
    signal.signal(signal.SIGTERM, lambda *a: stop.append(1))
    print('ready', flush=True)
    while not stop:
        now = time.monotonic()
        due = [q[0][0] for q in queues.values() if q]
        timeout = max(0.0, min(due) - now) if due else 0.2
        try:
            readable, _, _ = select.select(list(other), [], [], timeout)
        except InterruptedError:
            continue
        now = time.monotonic()
        for fd in readable:
            while True:
                try:
                    frame = os.read(fd, 65536)
                except BlockingIOError:
                    break
                s = stats[names[fd]]
                if rng.random() < loss:
                    s[1] += 1
                else:
                    s[0] += 1
                    queues[other[fd]].append((now + delay_s, frame))
        for fd, q in queues.items():
            while q and q[0][0] <= now:
                try:
                    os.write(fd, q.popleft()[1])
                except (BlockingIOError, OSError):
                    pass                # the device's queue is full: the
                                        # frame is lost, as on a wire
    for name, (fwd, drop) in stats.items():
        print(f'from {name}: forwarded {fwd} dropped {drop}', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
