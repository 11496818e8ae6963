"""Shared fixtures. ``ros_env``: loopback-only DDS in a random domain for this test process and
every subprocess it starts, with the package index pointing at this environment."""
import os
from pathlib import Path
import random
import sys

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope='session')
def ros_env():
    """Environment of the DDS tests (also set in os.environ); rclpy is initialised once."""
    import rclpy

    env = {
        'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
        'ROS_DOMAIN_ID': str(random.SystemRandom().randint(1, 100)),
        'AMENT_PREFIX_PATH': sys.prefix,
        'PYTHONPATH': os.pathsep.join(filter(None, [str(REPO), os.environ.get('PYTHONPATH')])),
        'PYTHONUNBUFFERED': '1',
    }
    os.environ.update(env)
    rclpy.init()
    yield dict(os.environ)
    rclpy.try_shutdown()
