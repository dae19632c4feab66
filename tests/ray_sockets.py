"""Run in a subprocess by tests/test_ray_loopback.py: the listening sockets of a local Ray run.

Runs kac-bench's Ray backend (execution.iter_results, 2 workers) and, while the workers are up,
lists the listening TCP / UDP sockets of this process and all its descendants with ``ss``.
Prints one JSON object: {"sockets": [[process, local address], ...], "results": n}.
"""

import json
import os
import subprocess
import sys

from kac_gym.benchmarks import execution


def descendants(root: int) -> set[int]:
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as fh:
                    ppid = int(fh.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            children.setdefault(ppid, []).append(int(entry))
    found, todo = set(), [root]
    while todo:
        pid = todo.pop()
        found.add(pid)
        todo.extend(children.get(pid, []))
    return found


def listening() -> list[list[str]]:
    pids = descendants(os.getpid())
    out = subprocess.run(["ss", "-Hlntup"], capture_output=True, text=True, check=True).stdout
    sockets = []
    for line in out.splitlines():
        fields = line.split()
        users = line[line.find("users:"):] if "users:" in line else ""
        owners = {int(p) for p in __import__("re").findall(r"pid=(\d+)", users)}
        if owners & pids:
            name = __import__("re").search(r'\(\("([^"]+)"', users).group(1)
            sockets.append([name, fields[4]])
    return sockets


def task(job, params):
    return job


jobs = list(range(8))
results = execution.iter_results(task, {}, jobs, workers=2, backend="ray")
seen = []
for i, result in enumerate(results):
    if i == 6:  # the instance and its workers are up
        seen = listening()
print(json.dumps({"sockets": seen, "results": i + 1}))
sys.exit(0)
