"""The source trees of the workspace's Python packages, for code that runs from the
repository without the install space (unit tests, validate, benchmarks)."""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: ament_python packages of the workspace, leaf first.
PACKAGES = ('bearing_common', 'bearing_bag', 'bearing_sim', 'bearing_diag', 'bearing_foxglove',
            'bearing_fleet')


def add_source_paths() -> None:
    """Put every package's source tree on sys.path (first), so imports do not hit a stale
    install."""
    for pkg in reversed(PACKAGES):
        p = str(ROOT / pkg)
        if p in sys.path:
            sys.path.remove(p)
        sys.path.insert(0, p)
