"""Integration-test helpers; the process handling lives in tools/rigproc.py (shared with the
demo)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'tools'))

from rigproc import (  # noqa: E402,F401
    ROOT,
    Collector,
    NodeProcess,
    another_isolated_domain_id,
    isolated_domain_id,
    ros_env,
    spin_until,
    spin_until_quiet,
    wait_matched,
)
