"""bag_repair: make a bag whose recording was cut short (SIGKILL, power loss, full disk) readable.

Usage::

    rig-run bearing_bag bag_repair BAG_DIR_OR_MCAP [--no-backup]

Every complete chunk is kept; each incomplete file gets a summary and footer, and
metadata.yaml is rewritten from the files. The originals stay as ``*.mcap.orig``
unless --no-backup.

Exit codes: 0 done (also when nothing needed repair), 2 bad argument (no such path, a
folder without .mcap files), 1 a file that cannot be repaired (not MCAP, no header, disk).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from bearing_bag import BagError
from bearing_bag.repair import repair_bag


def main(args=None) -> int:
    parser = argparse.ArgumentParser(prog='bag_repair', description=__doc__.split('\n')[0])
    parser.add_argument('bag', type=Path)
    parser.add_argument('--no-backup', action='store_true',
                        help='do not keep the original files as *.mcap.orig')
    ns = parser.parse_args(sys.argv[1:] if args is None else args)
    if not ns.bag.exists():
        parser.error(f'{ns.bag}: no such bag folder or file')
    if ns.bag.is_dir() and not any(ns.bag.glob('*.mcap')):
        parser.error(
            f'{ns.bag}: no .mcap files in this folder; give a bag folder or an .mcap file')
    try:
        reports = repair_bag(ns.bag, keep_backup=not ns.no_backup)
    except BagError as exc:
        print(f'bag_repair: error: {exc}', file=sys.stderr)
        return 1
    for r in reports:
        if r.was_complete:
            print(f'bag_repair: {r.path}: complete ({r.messages} messages), left as it is')
        else:
            print(f'bag_repair: {r.path}: repaired ({r.problem}); kept {r.messages} messages in '
                  f'{r.chunks} complete chunks, dropped {r.bytes_dropped} bytes of an '
                  'incomplete tail')
    return 0


if __name__ == '__main__':
    sys.exit(main())
