"""Atomic file writes: a temporary file in the target's folder, fsync, ``os.replace``, fsync the folder.

A reader (or a crash) never sees a half-written file; on any failure the
temporary file is removed and the old file, if any, is left as it was.
Used by the agents' ``save`` and by every whole-file write of ``kac-bench``
(summaries, config.json, trajectories, plots: ``write_bytes_atomic`` /
``write_text_atomic`` / ``write_json_atomic`` / ``write_frame_atomic``, each
with ``if_changed=True`` to leave a file that already holds the same bytes
untouched); the only place that renames a temporary file over a target.

File modes and links:

- a new file gets the mode ``open()`` would give it (``0o666`` minus the
  umask); a replaced file keeps its permission bits, never a setuid,
  setgid or sticky bit; a file without its owner's write bit (``0o444``)
  is not replaced (``PermissionError``, as ``open(path, "w")`` gives any
  user but root);
- a symlink is **followed**: the file it points to is replaced and the link
  stays (as ``open(path, "w")`` would write through it);
- the temporary file is named ``.NAME.PID.RANDOM.tmp``; one left by a process
  that died during a write (SIGKILL, power loss) is removed by the next write
  of the same file;
- after the rename the folder is fsynced, so the new name survives a crash.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path


def _umask() -> int:
    """The process umask (read from /proc on Linux, else set and restored)."""
    with contextlib.suppress(OSError, ValueError):
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _process_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, another user's
        return True
    return True


def remove_stale_temps(target: Path) -> list[Path]:
    """Remove the temporary files of ``target`` left by processes that no longer run."""
    removed = []
    for tmp in target.parent.glob(f".{target.name}.*.tmp"):
        pid_text = tmp.name[len(target.name) + 2:].split(".", 1)[0]
        if pid_text.isdigit() and int(pid_text) != os.getpid() and not _process_alive(int(pid_text)):
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()
                removed.append(tmp)
    return removed


def _fsync_dir(folder: Path) -> None:
    with contextlib.suppress(OSError):  # not every platform / file system can open a folder
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


@contextlib.contextmanager
def atomic_open(path, mode: str = "w", **kwargs):
    """Open a temporary file beside ``path``; on success it replaces ``path``.

    ``mode`` is ``"w"`` (text; ``kwargs`` go to ``open``) or ``"wb"``. See
    the module docstring for modes, symlinks and leftover temporary files.
    """
    target = Path(os.path.realpath(path))  # follow symlinks
    remove_stale_temps(target)
    try:
        file_mode = os.stat(target).st_mode & 0o777  # no setuid / setgid / sticky bit
    except FileNotFoundError:
        file_mode = 0o666 & ~_umask()
    else:
        if not file_mode & 0o200:
            raise PermissionError(f"{target} is read-only (mode {file_mode:#o}); not replacing it")
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.{os.getpid()}.", suffix=".tmp",
                               dir=target.parent)
    try:
        os.fchmod(fd, file_mode)
        with os.fdopen(fd, mode, **kwargs) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    _fsync_dir(target.parent)


def holds_bytes(path, data: bytes) -> bool:
    """Whether the file at ``path`` exists and holds exactly ``data``."""
    try:
        if os.path.getsize(path) != len(data):
            return False
        with open(path, "rb") as f:
            return f.read() == data
    except OSError:
        return False


def write_bytes_atomic(path, data: bytes, *, if_changed: bool = False) -> bool:
    """Write ``data`` to ``path`` atomically; return whether the file was written.

    With ``if_changed``, a file that already holds exactly ``data`` is left
    alone (bytes and modification time), so rerunning a command that
    produces the same output rewrites nothing.
    """
    if if_changed and holds_bytes(path, data):
        return False
    with atomic_open(path, "wb") as f:
        f.write(data)
    return True


def write_text_atomic(path, text: str, *, if_changed: bool = False) -> bool:
    """Write ``text`` (UTF-8) to ``path`` atomically; ``if_changed`` as :func:`write_bytes_atomic`."""
    return write_bytes_atomic(path, text.encode("utf-8"), if_changed=if_changed)


def write_json_atomic(path, data: dict, *, if_changed: bool = False) -> bool:
    """Write ``data`` as indented JSON to ``path`` atomically."""
    return write_text_atomic(path, json.dumps(data, indent=2, sort_keys=False) + "\n",
                             if_changed=if_changed)


def write_frame_atomic(path, frame, *, if_changed: bool = False) -> bool:
    """Write a pandas DataFrame as CSV (no index) to ``path`` atomically."""
    return write_text_atomic(path, frame.to_csv(index=False, lineterminator="\n"),
                             if_changed=if_changed)
