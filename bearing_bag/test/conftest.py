"""Shared helpers of the bag unit tests."""
import pytest


@pytest.fixture
def jazzy_store():
    """rosbags' own ROS 2 Jazzy type store (an independent implementation)."""
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_JAZZY)
