"""Unit tests import the packages from the source tree (not a possibly stale install
space); integration tests start the installed executables, which `make test` rebuilds
first when a source changed."""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent
for pkg in ('bearing_sim', 'bearing_diag'):
    sys.path.insert(0, str(ROOT / pkg))
