"""Shared fixtures. ``ros_env``: loopback-only DDS in a domain of this test process (see
:func:`dds_domain`) and every subprocess it starts, with the package index pointing at this
environment."""
import os
from pathlib import Path
import sys

import pytest

REPO = Path(__file__).resolve().parents[1]


def dds_domain():
    """ROS_DOMAIN_ID (1 to 100) of this test process.

    Under pytest-xdist (PYTEST_XDIST_WORKER = 'gw0', 'gw1', ...) the workers of one run share
    their parent, the controller: its process id plus the worker number gives each worker its
    own domain. Alone, the process id. Runs at the same time differ by their process ids.
    """
    worker = os.environ.get('PYTEST_XDIST_WORKER')
    if worker:
        return 1 + (os.getppid() + int(''.join(filter(str.isdigit, worker)) or 0)) % 100
    return 1 + os.getpid() % 100


@pytest.fixture(scope='session')
def ros_env():
    """Environment of the DDS tests (also set in os.environ); rclpy is initialised once."""
    import rclpy

    env = {
        'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
        'ROS_DOMAIN_ID': str(dds_domain()),
        'AMENT_PREFIX_PATH': sys.prefix,
        'PYTHONPATH': os.pathsep.join(filter(None, [str(REPO), os.environ.get('PYTHONPATH')])),
        'PYTHONUNBUFFERED': '1',
    }
    os.environ.update(env)
    rclpy.init()
    yield dict(os.environ)
    rclpy.try_shutdown()
