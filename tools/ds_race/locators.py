#!/usr/bin/env python3
"""What each client told the discovery server: its GUID prefix and metatraffic unicast locators.

    python tools/ds_race/locators.py RUN_DIR/server.strace

Reads the datagrams the server received (an ``strace -xx`` of it, as ``run.py --strace-server``
writes) and prints, per sender address and GUID prefix, the count of datagrams and the
metatraffic unicast locators announced in its DATA(p) (parameter 0x0032). Bytes 2-3 of a
Fast DDS prefix are the host id: ``7f.01`` is the fallback of a process that saw no running
non-loopback IPv4 interface when it started (docs/fleet.md).
"""
import collections
import re
import sys


def _bytes(text: str) -> bytes:
    return bytes(int(h, 16) for h in re.findall(r'\\x([0-9a-f]{2})', text))


def main() -> int:
    prefixes, locators = collections.Counter(), collections.Counter()
    for line in open(sys.argv[1], errors='replace'):
        m = re.search(r'recvfrom resumed>"([^"]*)".*inet_addr\("([^"]*)"\)', line)
        if not m:
            continue
        data, src = _bytes(m.group(1)), _bytes(m.group(2)).decode()
        if not data.startswith(b'RTPS'):
            continue
        prefix = data[8:20].hex('.')
        prefixes[(src, prefix)] += 1
        for loc in re.finditer(rb'\x32\x00\x18\x00\x01\x00\x00\x00', data):      # UDPv4 locator
            port = int.from_bytes(data[loc.end():loc.end() + 4], 'little')
            addr = '.'.join(str(x) for x in data[loc.end() + 16:loc.end() + 20])
            locators[(src, prefix)] = f'{addr}:{port}'
    for (src, prefix), n in prefixes.most_common():
        print(f'from {src:15s} prefix {prefix} ({n} datagrams): metatraffic unicast '
              f'{locators.get((src, prefix), "-")}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
