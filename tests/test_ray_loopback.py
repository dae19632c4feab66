"""A local Ray instance listens on 127.0.0.1 only (issue 19, item 3).

Before: 16 listening sockets, 9 on ``*``, 3 on 0.0.0.0, 1 on the machine's external address
(gcs_server, raylets, the driver, workers, the dashboard agent). The sockets are read with ``ss``
for the test process's own descendants, in a subprocess that runs kac-bench's Ray backend.
"""

import json
import os
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("ray")
ROOT = Path(__file__).resolve().parent.parent
LOOPBACK = ("127.0.0.1:", "[::ffff:127.0.0.1]:", "[::1]:")


def _ss_sees_processes() -> bool:
    """Whether ``ss`` shows this process as the owner of a socket it listens on."""
    if shutil.which("ss") is None:
        return False
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        probe.listen()
        out = subprocess.run(["ss", "-Hlntp"], capture_output=True, text=True).stdout
    return f"pid={os.getpid()}," in out


@pytest.mark.skipif(not _ss_sees_processes(), reason="ss can not show which process owns a socket here")
def test_every_ray_service_listens_on_loopback_only():
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(ROOT / "tests")])}
    env.pop("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", None)
    proc = subprocess.run([sys.executable, str(ROOT / "tests" / "ray_sockets.py")], capture_output=True,
                          text=True, env=env, timeout=300, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-3000:]
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert report["results"] == 8
    sockets = report["sockets"]
    names = {name for name, _ in sockets}
    assert {"gcs_server", "raylet"} <= names, sockets  # the sockets were seen at all
    outside = [(name, address) for name, address in sockets if not address.startswith(LOOPBACK)]
    assert not outside, f"listening beyond loopback: {outside} (all: {sockets})"


def test_the_switch_is_restored_after_a_local_run(monkeypatch):
    from kac_gym.benchmarks import execution

    monkeypatch.delenv(execution.RAY_CLUSTER_SWITCH, raising=False)
    restore = execution._ray_loopback_only()
    assert os.environ[execution.RAY_CLUSTER_SWITCH] == "0"
    restore()
    assert execution.RAY_CLUSTER_SWITCH not in os.environ
