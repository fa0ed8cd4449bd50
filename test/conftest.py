"""Test harness shared by every test: DDS isolation, an rclpy context per test, node processes.

- Each pytest run takes its own ROS_DOMAIN_ID (a free one, held by a lock file for the run), a
  private ROS_LOG_DIR, and localhost-only discovery, so two runs on one machine never see each
  other's nodes and no DDS traffic leaves loopback.
- ``ros_context`` / ``ros_node``: an rclpy context and a node for the test, shut down afterwards.
- ``launcher``: starts node processes by entry point (or a test node by script path) with a
  namespace, parameters and a params file, waits until they are discoverable, stops them by PID
  (SIGINT, SIGTERM, SIGKILL with a report), removes the Fast DDS shared-memory files they left, and
  attaches their logs to a failing test's report.
"""
from __future__ import annotations

import fcntl
import os
import shutil
import sys
import tempfile
from pathlib import Path

import pytest
from fowt_test_utils import Launcher

_DOMAIN_LOCK = None


def _claim_domain_id() -> int:
    """Lock and return a ROS domain id no other concurrent test run on this machine holds."""
    global _DOMAIN_LOCK
    lock_dir = Path(tempfile.gettempdir())
    start = os.getpid() % 100
    for offset in range(100):  # 130..229: away from the small ids people use by hand
        domain = 130 + (start + offset) % 100
        handle = open(lock_dir / f'fowt_hil_test_domain_{domain}.lock', 'w')
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.close()
            continue
        _DOMAIN_LOCK = handle
        return domain
    raise RuntimeError('no free ROS_DOMAIN_ID among 130..229 for this test run')


def pytest_configure(config):
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ['RMW_IMPLEMENTATION'] = 'rmw_fastrtps_cpp'
    os.environ['ROS_DOMAIN_ID'] = str(_claim_domain_id())
    log_dir = tempfile.mkdtemp(prefix='fowt_hil_roslog_')
    os.environ['ROS_LOG_DIR'] = log_dir
    config._fowt_log_dir = log_dir


def pytest_unconfigure(config):
    global _DOMAIN_LOCK
    shutil.rmtree(getattr(config, '_fowt_log_dir', ''), ignore_errors=True)
    if _DOMAIN_LOCK is not None:
        _DOMAIN_LOCK.close()
        _DOMAIN_LOCK = None


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    setattr(item, 'rep_' + report.when, report)
    launcher = item.funcargs.get('launcher') if hasattr(item, 'funcargs') else None
    if launcher is not None and report.failed and report.when in ('call', 'teardown'):
        for managed in launcher.processes:
            report.sections.append((f'node log: {managed.name} (pid {managed.pid})',
                                    managed.log_text()))


@pytest.fixture(scope='session')
def cache(tmp_path_factory):
    """Identification cache shared by the graph tests of this run: the first scenario run
    identifies the rigs (once per rig configuration), the others find it."""
    return tmp_path_factory.mktemp('identification_cache')


@pytest.fixture
def ros_context():
    """An initialised rclpy context for this test, shut down afterwards."""
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        context.try_shutdown()


@pytest.fixture
def ros_node(ros_context):
    """A plain rclpy node in the test process, for publishing, subscribing and graph queries."""
    import rclpy
    node = rclpy.create_node(f'test_probe_{os.getpid()}', context=ros_context)
    try:
        yield node
    finally:
        node.destroy_node()


@pytest.fixture
def launcher(tmp_path, request):
    """Node-process launcher for this test; stops everything and cleans up even on failure."""
    managed = Launcher(tmp_path / 'logs')
    try:
        yield managed
    finally:
        reports = managed.stop_all()
        forced = [r for r in reports if r.forced]
        for report in forced:
            sys.stderr.write(f'[launcher] {report.name} (pid {report.pid}) needed '
                             f'{report.signal_used} after {report.seconds:.1f} s\n')
