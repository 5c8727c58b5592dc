"""Unit tests import the packages from the source tree (not a possibly stale install
space); integration tests start the installed executables, which `make test` rebuilds
first when a source changed."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent / 'tools'))
from srcpath import add_source_paths  # noqa: E402

add_source_paths()
