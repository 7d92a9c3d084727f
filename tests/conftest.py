"""Shared fixtures: the presets, and hypothesis settings sized for CI."""

import os

import pytest
from hypothesis import HealthCheck, settings

import ifmdh_tf

settings.register_profile(
    "ci", max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile("dev", max_examples=10, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(scope="session")
def paper():
    return ifmdh_tf.presets.paper()


@pytest.fixture(scope="session")
def e_motor1():
    return ifmdh_tf.presets.e_motor1()


@pytest.fixture(scope="session")
def e_motor2():
    return ifmdh_tf.presets.e_motor2()
