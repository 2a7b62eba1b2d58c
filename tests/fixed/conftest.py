"""Shared fixtures of the fixed-grasp tests: the §9.2 arm pair."""

import pytest

from nsmb.studies.fixed_grasp.setup import dh_arm_pair


@pytest.fixture(scope="session")
def arm_pair():
    return dh_arm_pair()
