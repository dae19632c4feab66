"""Every file kac-bench reads: a regular file within a size cap, checked before reading.

A FIFO given as a settings file (or as an output folder's ``config.json``)
blocks ``open`` and ``read`` forever with no output, and ``/dev/zero`` (or a
symbolic link to it) is read until the process runs out of memory. The
readers here open the path without blocking (``O_NONBLOCK``: a FIFO opens at
once), take ``fstat`` of what was opened (the resolved path, so a swapped
file can not slip in between a check and the read), refuse anything that is
not a regular file and any file over its cap, then read at most cap + 1
bytes. :class:`FileRefused` names the file, what it is and the cap; the
command turns it into a usage error (exit code 2).

Caps (:data:`CAPS`): settings files (TOML) 1 MiB, ``config.json`` 64 MiB,
result CSVs 2 GiB.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

__all__ = ["CAPS", "FileRefused", "check_file", "read_bytes", "read_text"]

#: the size cap of each kind of file kac-bench reads, in bytes
CAPS = {"settings": 2**20, "config": 64 * 2**20, "csv": 2 * 2**30}


class FileRefused(Exception):
    """A file kac-bench was to read is not a regular file, or is larger than its cap."""


def _kind(mode: int) -> str:
    """A reader's name for the file type of ``mode``."""
    for test, name in ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def _refusal(path: Path, st: os.stat_result, cap: int, what: str) -> FileRefused | None:
    """Why the opened file ``st`` may not be read, or None."""
    if not stat.S_ISREG(st.st_mode):
        return FileRefused(f"{what} {str(path)!r} is {_kind(st.st_mode)}; kac-bench reads regular "
                           f"files only")
    if st.st_size > cap:
        return FileRefused(f"{what} {str(path)!r} has {st.st_size} bytes, larger than the cap of "
                           f"{cap} bytes")
    return None


def check_file(path, cap: int, what: str = "file") -> int:
    """The size of the regular file ``path`` if it is at most ``cap``, else :class:`FileRefused` (no read).

    For a reader that must open the file itself (pandas): the file's type and
    size are checked on the opened, resolved file.
    """
    path = Path(path)
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    try:
        st = os.fstat(fd)
    finally:
        os.close(fd)
    refusal = _refusal(path, st, cap, what)
    if refusal is not None:
        raise refusal
    return st.st_size


def read_bytes(path, cap: int, what: str = "file") -> bytes:
    """The bytes of the regular file ``path`` (at most ``cap``), else :class:`FileRefused`.

    ``what`` names the file in the message (``"--hyperparams"``, ``"config.json"``, ...).
    ``OSError`` (a missing file, no permission) is left to the caller.
    """
    path = Path(path)
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    try:
        refusal = _refusal(path, os.fstat(fd), cap, what)
        if refusal is not None:
            raise refusal
        os.set_blocking(fd, True)
        chunks, size = [], 0
        while size <= cap:
            chunk = os.read(fd, min(2**20, cap + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        if size > cap:  # grew while read
            raise FileRefused(f"{what} {str(path)!r} is larger than the cap of {cap} bytes")
        return b"".join(chunks)
    finally:
        os.close(fd)


def read_text(path, cap: int, what: str = "file", encoding: str = "utf-8") -> str:
    """:func:`read_bytes` decoded (``UnicodeDecodeError`` for text that is not ``encoding``)."""
    return read_bytes(path, cap, what).decode(encoding)
