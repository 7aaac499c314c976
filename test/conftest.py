"""Test isolation for DDS: localhost-only discovery, one ROS domain and rclpy context per test.

Set before rclpy loads anything: discovery never leaves this machine, and ament_index lookups
find the venv's share/ tree (nothing else sets AMENT_PREFIX_PATH for the PyPI wheels).
"""
import os
import sys

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.pop('ROS_LOCALHOST_ONLY', None)
_prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
if sys.prefix not in _prefixes:
    os.environ['AMENT_PREFIX_PATH'] = os.pathsep.join(_prefixes + [sys.prefix])


QUICK = os.environ.get('REFUEL_TEST_QUICK') == '1'  # make test-quick


@pytest.fixture(autouse=True)
def _no_process_in_quick_tests(request, monkeypatch):
    """make test-quick runs the tests marked neither ros nor process: one that starts a
    process anyway is a mislabelled test, and fails here saying so."""
    if not QUICK or request.node.get_closest_marker('process'):
        return
    import multiprocessing.process
    import subprocess

    def refuse(*args, **kwargs):
        pytest.fail('this test starts a process: mark it @pytest.mark.process', pytrace=False)
    monkeypatch.setattr(subprocess.Popen, '__init__', refuse)
    monkeypatch.setattr(multiprocessing.process.BaseProcess, 'start', refuse)


@pytest.fixture
def ros_domain():
    """A ROS_DOMAIN_ID no other process on this machine holds while the test runs."""
    domain_coordinator = pytest.importorskip('domain_coordinator')
    with domain_coordinator.domain_id() as domain:
        yield domain


@pytest.fixture
def ros_context(ros_domain):
    """An rclpy context of its own (no signal handlers), shut down after the test."""
    rclpy = pytest.importorskip('rclpy')
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain)
    yield context
    rclpy.try_shutdown(context=context)


@pytest.fixture
def harness(ros_context):
    """harness(**params): a sim_node under test with a probe (test/ros_harness.py), closed
    after the test."""
    from ros_harness import Harness
    made = []

    def make(**params):
        made.append(Harness(ros_context, **params))
        return made[-1]
    yield make
    for h in made:
        h.close()
