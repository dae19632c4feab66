"""The numba decorator of kac_gym's compiled kernels: one place for their compile options.

Every kernel is compiled on its own, once per argument-type signature, and
cached on disk (``cache=True``). Callers get its code inlined by LLVM
(``forceinline=True``: the LLVM ``alwaysinline`` attribute), not by numba's
IR inlining (``inline="always"``), which re-translates and re-types the
callee at every call site: the nested IR inlining of the first release made
the fused loop take ~28 s to compile from an empty cache (see
benchmarks/REPLICATION.md, "Engineering measurements"). LLVM inlining gives the same hot loop
while each kernel's numba pipeline runs once and its cached machine code is
shared by ``learn()`` and every specialization of the fused loop.

The other options are set explicitly, not left to numba's flag inheritance
(a callee compiled while its caller is being compiled inherits the caller's
``nrt`` / ``error_model`` / ``forceinline`` unless they are set, so its code
would depend on which caller compiled it first):

- ``_nrt=False``: no reference counting. The kernels work in place and
  allocate nothing; with NRT, every array argument of an inlined kernel
  costs an atomic increment / decrement per call (see the fused loop);
- ``error_model="numpy"``: float division by zero gives inf / NaN instead
  of a checked branch that raises ``ZeroDivisionError``. No divisor in the
  kernels can be zero for validated inputs (S >= 1, sigma > 0, tile widths
  > 0, N >= 1), so results are unchanged.
"""

from __future__ import annotations

import time

import numba
import numba.core.event
import numba.core.typing.typeof

#: The options of :func:`kernel` (without ``forceinline``).
KERNEL_OPTIONS = {"cache": True, "_nrt": False, "error_model": "numpy"}


def kernel(func=None, *, inline: bool = True, dispatch: bool = False):
    """``numba.njit`` with kac_gym's kernel options; ``inline=False`` for a kernel kept as a call.

    Use as ``@kernel`` (inlined into compiled callers by LLVM) or
    ``@kernel(inline=False)`` (a real call: code run once per trial, or
    cold paths whose inlining would only cost compile time).

    ``@kernel(dispatch=True)`` is for the few functions that branch on a
    compile-time constant argument (the critic kind of the step body): they
    are inlined in numba's IR (``inline="always"``), so that the caller's
    constant prunes the other branches before typing and each
    specialization compiles only the kernels it runs. They only branch and
    call kernels, so their IR inlining costs little compile time.
    """
    if dispatch:
        decorator = numba.njit(inline="always", **KERNEL_OPTIONS)
    else:
        decorator = numba.njit(forceinline=inline, **KERNEL_OPTIONS)
    if func is None:
        return decorator
    return decorator(func)


def ensure_compiled(dispatcher, args) -> float:
    """Make ``dispatcher`` ready for ``args`` (compile it, or load it from the disk cache).

    Returns the seconds this took: 0.0 if it was ready (already used with
    these argument types in this process). Callers time the call itself
    afterwards, so that their timings leave out compilation.
    """
    signature = tuple(numba.typeof(a, numba.core.typing.typeof.Purpose.argument) for a in args)
    if signature in dispatcher.overloads:
        return 0.0
    start = time.perf_counter()
    dispatcher.compile(signature)
    return time.perf_counter() - start


class CompileWatch(numba.core.event.Listener):
    """Watch numba compile kernels in this process (a context manager; numba's event API).

    Loading a kernel from the disk cache is not a compilation. ``on_first``
    (if given) is called when the first compilation starts, e.g. to say that
    kernels are compiling; afterwards ``compiled`` tells whether anything
    compiled and ``compile_s`` the seconds spent compiling (outermost
    compilations only: a kernel compiles the kernels it calls).
    """

    def __init__(self, on_first=None):
        self.on_first = on_first
        self.compiled = False
        self.compile_s = 0.0
        self._depth = 0
        self._start = 0.0
        self._installed = None

    def on_start(self, event) -> None:
        if self._depth == 0:
            if not self.compiled and self.on_first is not None:
                self.on_first()
            self.compiled = True
            self._start = time.perf_counter()
        self._depth += 1

    def on_end(self, event) -> None:
        self._depth -= 1
        if self._depth == 0:
            self.compile_s += time.perf_counter() - self._start

    def __enter__(self):
        self._installed = numba.core.event.install_listener("numba:compile", self)
        self._installed.__enter__()
        return self

    def __exit__(self, *exc):
        return self._installed.__exit__(*exc)
