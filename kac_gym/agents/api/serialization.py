"""Save / load agents as a zip of JSON and ``.npy`` arrays, without pickle.

Layout of the zip::

    data.json        format version, package version, class name,
                     hyperparameters, spaces, num_timesteps, RNG state
    arrays/NAME.npy  one float64 array per learned parameter

Loading an untrusted file can not run code (SB3's cloudpickle format can),
can not hang and can not allocate more than the caps below: a path must be a
regular file (a FIFO, a device such as ``/dev/zero`` or a directory is
refused without reading), its size and its members' count and declared sizes
are checked before anything is decompressed, and each array's ``.npy``
header (shape, dtype) is checked against the agent before its data is read.
Every failure of a corrupt or hostile file raises :class:`CorruptModelError`
(a ``ValueError``) naming the file and the member.

``save`` / ``load`` also take binary file objects (``io.BytesIO``, an open
file): the zip is written to / read from the object as it is (not atomic).
Writes to a path are atomic (:func:`kac_gym.atomic_write.atomic_open`).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import stat
import struct
import zipfile
import zlib
from pathlib import Path

import numpy as np

from kac_gym.agents.limits import MAX_ARRAY_BYTES
from kac_gym.atomic_write import atomic_open

FORMAT_VERSION = 2
#: the versions load() reads (1: the critic arrays were ``z`` / ``trace``, see ``BaseAgent.load``)
READABLE_VERSIONS = (1, 2)
_DATA = "data.json"
_ARRAYS = "arrays/"

#: what zipfile / zlib / numpy raise on a corrupt stream (turned into CorruptModelError)
_READ_ERRORS = (zipfile.BadZipFile, zipfile.LargeZipFile, zlib.error, struct.error, EOFError,
                OSError, ValueError, NotImplementedError, RuntimeError, OverflowError)

#: largest model file read (the largest agent within the caps is ~530 MiB uncompressed)
MAX_FILE_BYTES = 2**30
#: most members in a model file (data.json and four arrays today)
MAX_MEMBERS = 16
#: largest data.json (uncompressed)
MAX_JSON_BYTES = 2**20
#: largest array member (uncompressed): one array within the agents' caps, plus its header
MAX_MEMBER_BYTES = MAX_ARRAY_BYTES + 2**16


class CorruptModelError(ValueError):
    """A model file is not a valid kac_gym agent file (truncated, edited, hostile).

    Attributes:
        source: the file's path (or ``repr`` of the file object).
        member: the zip member at fault (``"data.json"``, ``"arrays/P.npy"``), or
            None when the file as a whole is at fault.
    """

    def __init__(self, source: str, member: str | None, problem: str) -> None:
        where = f"{source!r}" if member is None else f"{source!r}, member {member!r}"
        super().__init__(f"{where}: {problem}")
        self.source, self.member, self.problem = source, member, problem


def is_file_object(target) -> bool:
    """True for a binary file object (has ``read`` or ``write``), False for a path."""
    return hasattr(target, "read") or hasattr(target, "write")


def zip_path(path) -> Path:
    """SB3's convention: a path without a suffix gets ``.zip``."""
    path = Path(path)
    return path if path.suffix else path.with_suffix(".zip")


def write_agent_zip(target, data: dict, arrays: dict[str, np.ndarray]):
    """Write ``data`` (JSON-able) and ``arrays`` as a zip to ``target``; return the path or the file.

    ``target`` is a path (written atomically, see :func:`kac_gym.atomic_write.atomic_open`)
    or a binary file object (written at its position, left open).
    """
    payload = {"format_version": FORMAT_VERSION, **data}
    if is_file_object(target):
        _write_zip(target, payload, arrays)
        return target
    path = zip_path(target)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_open(path, "wb") as fh:
        _write_zip(fh, payload, arrays)
    return path


def _write_zip(fh, payload: dict, arrays: dict[str, np.ndarray]) -> None:
    with zipfile.ZipFile(fh, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.writestr(_DATA, json.dumps(payload, indent=2, sort_keys=True))
        for name, array in arrays.items():
            buf = io.BytesIO()
            np.save(buf, np.ascontiguousarray(array), allow_pickle=False)
            zf.writestr(f"{_ARRAYS}{name}.npy", buf.getvalue())


def _open_regular_file(path) -> tuple[io.BufferedReader, str]:
    """Open ``path`` for reading if it is a regular file within ``MAX_FILE_BYTES``.

    Opened with ``O_NONBLOCK`` and checked with ``fstat`` on the open
    descriptor, so a FIFO does not block and there is no race between the
    check and the read. Symlinks are followed.
    """
    path = Path(path)
    if not path.exists() and zip_path(path).exists():
        path = zip_path(path)
    if not path.exists():
        raise FileNotFoundError(f"no saved agent at {str(path)!r}")
    source = str(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except IsADirectoryError:
        raise CorruptModelError(source, None, "is a directory, not a saved agent") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise CorruptModelError(source, None, "is not a regular file (a device, FIFO or "
                                                  "socket); refusing to read it")
        if info.st_size > MAX_FILE_BYTES:
            raise CorruptModelError(source, None, f"is {info.st_size} bytes, more than the cap "
                                                  f"of {MAX_FILE_BYTES} bytes of a model file")
        os.set_blocking(fd, True)
        return os.fdopen(fd, "rb"), source
    except BaseException:
        os.close(fd)
        raise


def _file_object_source(fh) -> tuple[io.IOBase, str]:
    """A view of a file object that holds at most ``MAX_FILE_BYTES``, and its name for messages.

    zipfile must never read the object itself: its end-record search reads
    without a limit, and an object whose ``seek`` lies (``open("/dev/zero",
    "rb")`` is "seekable", of size 0, and reads zeros forever) grew to
    gigabytes. So:

    - a seekable object backed by a regular file (``fileno`` + ``fstat``), or
      one without a descriptor (``io.BytesIO``), has its size measured by
      seeking to its end; over the cap it is refused, else zipfile reads it
      through :class:`_CappedView`, which returns no byte past that size;
    - a character or block device (``/dev/zero``) is refused without a read,
      as :func:`_open_regular_file` refuses its path;
    - any other object (a pipe, a socket, a non-seekable stream) is read
      through the cap: at most
      ``MAX_FILE_BYTES + 1`` bytes, in 1 MiB chunks, into memory (more is
      refused). A stream blocks as long as its writer neither writes nor
      closes it, as every read of a stream does.
    """
    source = str(getattr(fh, "name", None) or repr(fh))
    if not callable(getattr(fh, "read", None)):
        raise TypeError(f"load() needs a path or a binary file object, got {fh!r}")
    if _is_sized(fh):
        start = fh.tell()
        size = fh.seek(0, io.SEEK_END) - start
        fh.seek(start)
        if size > MAX_FILE_BYTES:
            raise CorruptModelError(source, None, f"holds {size} bytes, more than the cap of "
                                                  f"{MAX_FILE_BYTES} bytes of a model file")
        return _CappedView(fh, start, size), source
    if _is_device(fh):
        raise CorruptModelError(source, None, "is a device, not a saved agent; refusing to read it")
    buffer, total = io.BytesIO(), 0
    while total <= MAX_FILE_BYTES:
        chunk = fh.read(min(_CHUNK_BYTES, MAX_FILE_BYTES + 1 - total))
        if not isinstance(chunk, bytes | bytearray):
            raise TypeError(f"load() needs a binary file object, got {fh!r}")
        if not chunk:
            break
        buffer.write(chunk)
        total += len(chunk)
    if total > MAX_FILE_BYTES:
        raise CorruptModelError(source, None, f"holds more than the cap of {MAX_FILE_BYTES} "
                                              f"bytes of a model file")
    buffer.seek(0)
    return buffer, source


#: read size of a stream read through the cap
_CHUNK_BYTES = 2**20


def _is_sized(fh) -> bool:
    """Whether ``fh``'s size can be trusted from seeking: seekable, and a regular file if it has a descriptor."""
    try:
        if not fh.seekable():
            return False
    except (AttributeError, OSError, ValueError):
        return False
    try:
        fd = fh.fileno()
    except (AttributeError, OSError, ValueError, io.UnsupportedOperation):
        return True  # in memory (io.BytesIO) or a wrapper without a descriptor
    try:
        return stat.S_ISREG(os.fstat(fd).st_mode)
    except (OSError, TypeError, ValueError):
        return False


def _is_device(fh) -> bool:
    """Whether ``fh`` has a descriptor of a character or block device (``/dev/zero``, a disk)."""
    try:
        mode = os.fstat(fh.fileno()).st_mode
    except (AttributeError, OSError, TypeError, ValueError, io.UnsupportedOperation):
        return False
    return stat.S_ISCHR(mode) or stat.S_ISBLK(mode)


class _CappedView(io.RawIOBase):
    """A read-only, seekable window ``[start, start + size)`` of a file object.

    What zipfile reads of a file object: no read returns bytes past the
    window, so an object that grows or lies about its size can not make
    zipfile read more than ``size`` bytes.
    """

    def __init__(self, fh, start: int, size: int) -> None:
        super().__init__()
        self._fh, self._start, self._size, self._pos = fh, start, size, 0

    def readable(self) -> bool:
        return True

    def seekable(self) -> bool:
        return True

    def tell(self) -> int:
        return self._pos

    def seek(self, offset: int, whence: int = io.SEEK_SET) -> int:
        base = {io.SEEK_SET: 0, io.SEEK_CUR: self._pos, io.SEEK_END: self._size}[whence]
        position = base + offset
        if position < 0:
            raise OSError("negative seek position")
        self._pos = position
        return position

    def readinto(self, buffer) -> int:
        n = max(0, min(len(buffer), self._size - self._pos))
        if n == 0:
            return 0
        self._fh.seek(self._start + self._pos)
        data = self._fh.read(n)
        if not isinstance(data, bytes | bytearray):
            raise TypeError("load() needs a binary file object")
        data = data[:n]
        buffer[: len(data)] = data
        self._pos += len(data)
        return len(data)


class AgentZip:
    """An open model file: ``data`` (the parsed data.json), ``array_names``, :meth:`read_into`.

    Use as a context manager (:func:`open_agent_zip`). Arrays are read one at
    a time into arrays the caller allocated, after their header was checked.
    """

    def __init__(self, zf: zipfile.ZipFile, source: str) -> None:
        self.zf, self.source = zf, source
        infos = zf.infolist()
        if len(infos) > MAX_MEMBERS:
            raise CorruptModelError(source, None, f"has {len(infos)} members, more than the cap "
                                                  f"of {MAX_MEMBERS}")
        self._infos = {info.filename: info for info in infos}
        if len(self._infos) != len(infos):  # zipfile would read the last one of each name
            twice = sorted({i.filename for i in infos if sum(j.filename == i.filename for j in infos) > 1})
            raise CorruptModelError(source, None, f"holds member(s) {twice} more than once")
        if _DATA not in self._infos:
            raise CorruptModelError(source, None, f"is not a kac_gym agent file (no {_DATA} inside)")
        self.array_names = sorted(name[len(_ARRAYS):-4] for name in self._infos
                                  if name.startswith(_ARRAYS) and name.endswith(".npy"))
        self.data = self._read_data()

    def declared_size(self, name: str) -> int | None:
        """The uncompressed size the zip directory declares for array ``name``, or None if it is absent."""
        info = self._infos.get(f"{_ARRAYS}{name}.npy")
        return None if info is None else info.file_size

    def error(self, member: str | None, problem: str) -> CorruptModelError:
        """A :class:`CorruptModelError` about ``member`` of this file."""
        return CorruptModelError(self.source, member, problem)

    def _read_member(self, name: str, cap: int) -> bytes:
        info = self._infos[name]
        if info.file_size > cap:
            raise self.error(name, f"declares {info.file_size} bytes, more than the cap of {cap}")
        try:
            with self.zf.open(info) as fh:
                return fh.read(cap + 1)
        except _READ_ERRORS as exc:
            raise self.error(name, f"can not be read (truncated or corrupted): {exc}") from None

    def _read_data(self) -> dict:
        raw = self._read_member(_DATA, MAX_JSON_BYTES)
        try:
            data = json.loads(raw.decode("utf-8"))
        except (ValueError, RecursionError) as exc:  # JSONDecodeError, UnicodeDecodeError
            raise self.error(_DATA, f"is not valid UTF-8 JSON: {exc}") from None
        found = data.get("format_version") if isinstance(data, dict) else None
        if isinstance(found, bool) or found not in READABLE_VERSIONS:
            raise self.error(_DATA, f"has format version {found!r}; this kac_gym reads "
                                    f"versions {list(READABLE_VERSIONS)}")
        return data

    def _npy_header(self, fh, member: str):
        """(shape, fortran_order, dtype) of a ``.npy`` stream, or CorruptModelError.

        NumPy's own messages are not passed on: for a long header they advise
        ``allow_pickle=True``, which is never right for an untrusted file.
        """
        try:
            version = np.lib.format.read_magic(fh)
            if version == (1, 0):
                return np.lib.format.read_array_header_1_0(fh, max_header_size=10_000)
            if version in ((2, 0), (3, 0)):
                return np.lib.format.read_array_header_2_0(fh, max_header_size=10_000)
        except (zipfile.BadZipFile, zlib.error, EOFError, OSError) as exc:
            raise self.error(member, f"can not be read (truncated or corrupted): {exc}") from None
        except Exception:  # noqa: BLE001 - numpy's header parser (ast, tokenize) on untrusted text
            pass
        raise self.error(member, "does not start with a valid .npy header (at most 10000 "
                                 "bytes, a plain dtype, a shape of non-negative ints)")

    def read_into(self, name: str, out: np.ndarray) -> None:
        """Read array ``name`` into ``out`` (C-contiguous float64) after checking its header.

        Checks, in order: the member exists and is within ``MAX_MEMBER_BYTES``;
        the ``.npy`` header is valid, C-ordered, with ``out``'s shape and dtype;
        the data has exactly the bytes the header implies (and a good CRC);
        every value is finite.
        """
        member = f"{_ARRAYS}{name}.npy"
        if member not in self._infos:
            raise self.error(member, "is missing")
        info = self._infos[member]
        if info.file_size > MAX_MEMBER_BYTES:
            raise self.error(member, f"declares {info.file_size} bytes, more than the cap of "
                                     f"{MAX_MEMBER_BYTES}")
        try:
            with self.zf.open(info) as fh:
                shape, fortran, dtype = self._npy_header(fh, member)
                if fortran or dtype != out.dtype or tuple(shape) != out.shape:
                    order = "Fortran" if fortran else "C"
                    raise self.error(member, f"holds a {order}-order {dtype} array of shape "
                                             f"{tuple(shape)}; expected a C-order {out.dtype} "
                                             f"array of shape {out.shape}")
                view = memoryview(out.reshape(-1)).cast("B")
                got = fh.readinto(view)
                if got != out.nbytes or fh.read(1):
                    raise self.error(member, f"holds {got} bytes of data, its header implies "
                                             f"{out.nbytes}")
        except CorruptModelError:
            raise
        except _READ_ERRORS as exc:
            raise self.error(member, f"can not be read (truncated or corrupted): {exc}") from None
        if not np.isfinite(out).all():
            raise self.error(member, "holds inf or NaN values")


@contextlib.contextmanager
def open_agent_zip(target):
    """Open a model file (a path or a binary file object) as an :class:`AgentZip`.

    Raises ``FileNotFoundError`` for a missing path and
    :class:`CorruptModelError` for everything that is not a valid model file.
    """
    if is_file_object(target):
        fh, source = _file_object_source(target)
        owned = False
    else:
        fh, source = _open_regular_file(target)
        owned = True
    try:
        try:
            zf = zipfile.ZipFile(fh, "r")
        except _READ_ERRORS as exc:
            raise CorruptModelError(source, None, f"is not a valid zip file (truncated or "
                                                  f"corrupted): {exc}") from None
        with zf:
            yield AgentZip(zf, source)
    finally:
        if owned:
            fh.close()


def check_covariance(model: AgentZip, P: np.ndarray) -> None:
    """``P`` (loaded from ``model``) is symmetric and positive definite, else CorruptModelError.

    The test of :func:`kac_gym.agents.api.parameter_checks.covariance_problem`.
    """
    from kac_gym.agents.api.parameter_checks import covariance_problem

    problem = covariance_problem(P)
    if problem is not None:
        raise model.error(f"{_ARRAYS}P.npy", problem)
