"""Shared fixtures of the fixed-grasp tests: the §9.2 arm pair as the
plain-DH oracle (``oracle_dh_arm.py``)."""

import pytest

from tests.fixed.oracle_dh_arm import dh_arm_pair


@pytest.fixture(scope="session")
def arm_pair():
    return dh_arm_pair()
