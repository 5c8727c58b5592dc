"""Shared helpers of the bag unit tests."""
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
SHARED_REAL = ROOT.parent / 'shared' / 'data' / 'real'
CWRU_OR = SHARED_REAL / 'cwru' / '12k_Drive_End_OR007@6_0_130.mat'


@pytest.fixture
def jazzy_store():
    """rosbags' own ROS 2 Jazzy type store (an independent implementation)."""
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_JAZZY)
