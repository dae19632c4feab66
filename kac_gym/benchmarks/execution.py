"""Execution: what a run is (a job, its seed, its env, its result) and where runs execute.

- :class:`Job` / :class:`RunResult` / :class:`Trajectory`: plain data, cheap to
  send between processes (workers build results; the parent's results store
  writes them);
- :func:`run_seed` / :func:`build_jobs`: seeds are a pure function of the base
  seed and the run index. Every algorithm of one run index gets the same seed
  (paired comparison), and the seed never depends on the order in which runs
  are executed, the number of workers or the backend;
- :func:`make_env`: the two benchmark envs with the protocol's episode limit;
- :class:`TableRun`: what a table command runs, once its input is checked
  (built by a protocol's ``plan``, run by :func:`kac_gym.benchmarks.cli.run_table`);
- :func:`run_jobs`: skip the jobs already done, warm numba's cache up in this
  process (the first job of each algorithm, shortened to a throw-away or as
  a real run), then run the rest and hand each result to ``record`` as soon as
  it arrives, under a tqdm progress bar with ETA;
- the backends: in this process, a process pool, or Ray tasks. Each yields
  results as jobs finish (completion order); results are identical whatever
  the backend, because a job depends only on its own seed. Workers are
  started once and reused for all jobs, with one thread each (numba, BLAS
  and torch).

Imported by workers: no pandas, no torch at module level.
"""

from __future__ import annotations

import contextlib
import itertools
import logging
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Collection, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from tqdm import tqdm

from kac_gym.benchmarks.interrupts import raise_if_interrupted

if TYPE_CHECKING:  # annotations only
    from kac_gym.benchmarks.store import OutputSpec

log = logging.getLogger("kac_bench")


# ----------------------------------------------------------------------------- jobs and results

@dataclass(frozen=True)
class Job:
    """One run of one algorithm: everything a worker needs to reproduce it."""

    algo: str
    run: int
    seed: int
    agent_kwargs: dict = field(default_factory=dict)
    env_kwargs: dict = field(default_factory=dict)
    reset: dict = field(default_factory=dict)  # {"low": l, "high": h} start state, or {} (env default)

    @property
    def key(self) -> tuple[str, int]:
        """(algo, run): the identity of the run in the output files."""
        return (self.algo, self.run)


@dataclass
class Trajectory:
    """States and actions of one trial, for Fig. 5 / Fig. 7 style plots."""

    trial: int                # 1-based index of the trial
    success: bool             # whether that trial was a success
    dt: float                 # seconds per step
    states: np.ndarray        # float64[T, 4]
    actions: np.ndarray       # float64[T]


@dataclass
class RunResult:
    """The outcome of one job.

    ``row`` holds the run-level columns (without algo / run, which come from
    the job); ``trials`` the per-trial columns as arrays of equal length.
    ``compile_s`` is the time spent compiling the compiled loop, or loading it
    from numba's disk cache (first run of an algorithm in a process), which
    the row's ``wall_s`` leaves out; it is not a CSV column.
    """

    job: Job
    row: dict
    trials: dict[str, np.ndarray] = field(default_factory=dict)
    trajectory: Trajectory | None = None
    compile_s: float = 0.0
    #: the trained agent as a model file's bytes (``--save-model``), or None
    model: bytes | None = None


def saved_model(agent, params: dict) -> bytes | None:
    """``agent`` saved to bytes when the command asked for ``--save-model`` (else None).

    No-learning controls without ``save`` (the random policy) give None.
    """
    if not params.get("save_model") or not hasattr(agent, "save"):
        return None
    import io

    buffer = io.BytesIO()
    agent.save(buffer)
    return buffer.getvalue()


Task = Callable[[Job, dict], RunResult]


def run_seed(base_seed: int, run_index: int) -> int:
    """Seed of run ``run_index`` for the base seed ``base_seed`` (a uint32)."""
    return int(np.random.SeedSequence([base_seed, run_index]).generate_state(1)[0])


def kwargs_for(algo: str, agent_args: dict) -> dict:
    """Keyword arguments of ``algo``: the common ones (``"*"``), then its own.

    The no-learning controls take the common ones they accept
    (:func:`accepted_agent_keys`) and ignore the rest, the rule sweeps apply
    too: ``random`` none, ``frozen`` KAC's but the ones it fixes
    (``FrozenAgent.fixed_hyperparameters``); arguments given for the control
    itself (``random:KEY=...``) are passed as they are.
    """
    from kac_gym.agents import CONTROLS

    common = dict(agent_args.get("*", {}))
    if algo in CONTROLS:
        accepted = accepted_agent_keys(algo)
        common = {k: v for k, v in common.items() if k in accepted}
    return {**common, **agent_args.get(algo, {})}


def accepted_agent_keys(algo: str) -> set[str]:
    """Keyword arguments the agent class of ``algo`` accepts (no env / seed / verbose)."""
    import inspect

    from kac_gym.agents import ALGOS, CONTROLS
    from kac_gym.agents.api.base_agent import BaseAgent
    from kac_gym.agents.api.generic_preset import ADAPTATION_DEFAULTS, DISCRETE_DEFAULTS

    cls = ALGOS.get(algo) or CONTROLS[algo]
    if not issubclass(cls, BaseAgent):  # the random control takes no hyperparameters
        return set()
    base = set(inspect.signature(BaseAgent.__init__).parameters)
    base -= {"self", "env", "seed", "verbose", "own"}
    base |= set(ADAPTATION_DEFAULTS) | set(DISCRETE_DEFAULTS)  # taken by every agent (keyword arguments beyond the paper)
    return (base | set(cls._own_hyperparameters)) - set(getattr(cls, "fixed_hyperparameters", ()))


def build_jobs(algos: list[str], runs: int, base_seed: int, agent_args: dict,
               env_args: dict) -> Iterator[Job]:
    """Jobs in run-major order (every algo of run 0, then run 1, ...), made lazily."""
    return (Job(algo=algo, run=run, seed=run_seed(base_seed, run),
                agent_kwargs=kwargs_for(algo, agent_args), env_kwargs=dict(env_args))
            for run in range(runs) for algo in algos)


def protocol_run(algos: list[str], runs: int, base_seed: int) -> Callable[[str, int, str], bool]:
    """Whether a stored run row (algo, run, seed text) belongs to this protocol."""
    wanted = set(algos)
    return lambda algo, run, seed: (algo in wanted and 0 <= run < runs
                                    and seed == str(run_seed(base_seed, run)))


# ----------------------------------------------------------------------------- the benchmark envs

ENV_IDS = {"cartpole": "KACCartPole-v0", "acrobot": "KACAcrobot-v0"}
DEFAULT_STEP_SECONDS = {"cartpole": 0.02, "acrobot": 0.2}


def make_env(name: str, max_episode_steps: int, env_kwargs: dict | None = None):
    """``gymnasium.make`` the env ``name`` with a TimeLimit of ``max_episode_steps``."""
    import gymnasium as gym

    import kac_gym  # noqa: F401  registers the env ids
    from kac_gym.benchmarks.env_args import check_env_args

    check_env_args(ENV_IDS[name], env_kwargs or {})  # ValueError naming the key and its type
    return gym.make(ENV_IDS[name], max_episode_steps=max_episode_steps, **(env_kwargs or {}))


def step_seconds(name: str, env) -> float:
    """Seconds of simulated time per env step (cart-pole ``tau``, acrobot ``dt``)."""
    unwrapped = env.unwrapped
    value = getattr(unwrapped, "tau", None) if name == "cartpole" else getattr(unwrapped, "dt", None)
    return float(value) if value is not None else DEFAULT_STEP_SECONDS[name]


def recorded_trajectory(res, trial: int, success: bool, dt: float) -> Trajectory | None:
    """The trial ``learn_trials`` recorded (``res``: its TrialsResult), or None if it recorded none.

    A trajectory holds T + 1 states (initial state included) and T actions: the
    actions are aligned with the states, NaN after the last action.
    """
    if res.trajectory is None:
        return None
    states = np.asarray(res.trajectory, dtype=np.float64)
    actions = np.full(len(states), np.nan)
    if res.actions is not None:
        a = np.asarray(res.actions, dtype=np.float64).ravel()[:len(states)]
        actions[: len(a)] = a
    return Trajectory(trial=trial, success=success, dt=dt, states=states, actions=actions)


# ----------------------------------------------------------------------------- a table run

@dataclass
class TableRun:
    """Everything a table command needs after its input was checked (a protocol's ``plan``)."""

    command: str                 # config.json key, e.g. "cartpole", "sb3_acrobot"
    spec: OutputSpec
    task: Task
    params: dict                 # sent to every job
    protocol: dict               # recorded in config.json, checked on resume
    algos: list[str]
    runs: int
    summarize: Callable          # (runs_df, trials_df, algos) -> summary DataFrame
    format_table: Callable       # summary DataFrame -> str
    title: str | Callable        # or summary DataFrame -> str (a heading that counts its rows)
    #: algorithms whose first run warms numba's cache in this process before the
    #: workers start (None: all of them; the kac_gym agents' runs are compiled loops)
    warm_algos: list[str] | None = None
    #: overrides of ``params`` that shorten a warm-up run to a throw-away (e.g. one
    #: trial) which compiles what the real runs use; None: warm up with real first runs
    warmup_params: dict | None = None
    schedule: Callable | None = None  # jobs -> the jobs to run, in order (default: all, run-major)
    #: algorithms whose rows the folder's files hold, in file order (None: ``algos``); the
    #: gym command adds algorithms to a folder over several invocations
    file_algos: list[str] | None = None
    #: the protocol compared with the folder's on resume (None: ``protocol``)
    resume_protocol: dict | None = None
    #: ``plot(out) -> files``: the protocol's plots of the folder (None: no plots)
    plot: Callable | None = None
    #: whether config.json records the torch / SB3 versions
    with_sb3: bool = False


# ----------------------------------------------------------------------------- run the jobs

@dataclass
class JobsRun:
    """What :func:`run_jobs` did: how many runs it ran, and the kernels' compile time.

    ``kernels`` (empty if no warm-up ran): ``compiled`` (whether numba
    compiled anything here, i.e. the disk cache lacked kernels),
    ``compile_s`` (seconds numba spent compiling here during the warm-up,
    before the workers started), ``warmup_load_s`` (seconds the warm-up runs
    spent compiling or loading their compiled loop, ``RunResult.compile_s``),
    ``worker_load_s`` (the same for the other runs: loading the loops from
    the cache, once per worker and algorithm). The runs' ``wall_s`` leave
    out the ``compile_s`` of their ``RunResult``.
    """

    ran: int
    kernels: dict = field(default_factory=dict)


#: how far ahead run_jobs looks in the (lazy) job stream for the first job of each algorithm
WARM_LOOKAHEAD = 100_000


def run_jobs(jobs: Iterable[Job], total: int, task: Task, params: dict, *,
             done: Collection, record: Callable[[RunResult], None],
             workers: int = 1, backend: str = "local", address: str | None = None,
             progress: bool = True, desc: str = "runs", warm_algos: Collection[str] = (),
             warmup_params: dict | None = None) -> JobsRun:
    """Run the ``total`` jobs (an iterable, consumed lazily) whose key is not in ``done``.

    ``done`` holds the keys of the finished runs among these jobs (the results
    store's); ``record(result)`` stores each result as soon as it arrives.
    ``warmup_params`` (overrides of ``params``, e.g. a budget of one trial)
    make the warm-up runs short throw-aways that compile exactly what the real
    runs use (same argument types), so that all real runs go to the workers;
    without them the warm-up runs are the real first runs.
    """
    skipped = len(done)
    todo: Iterator[Job] = (job for job in jobs if job.key not in done)
    if skipped:
        log.info("%s: resuming, %d of %d runs already done", desc, skipped, total)
    log.info("%s: running %d runs (%s backend, %d worker(s))", desc, total - skipped, backend, workers)
    start = time.perf_counter()
    first, todo = _first_job_of_each(todo, warm_algos)
    throwaway = warmup_params is not None
    kernels = {}
    ran = 0
    if first:
        results, kernels = _warm_up(first, task, {**params, **(warmup_params or {})}, desc)
        raise_if_interrupted()
        if not throwaway:
            for result in results:
                record(result)
            ran = len(results)
            warmed = {job.key for job in first}
            todo = (job for job in todo if job.key not in warmed)
    worker_load_s = 0.0
    with tqdm(total=total, initial=skipped + ran, desc=desc, unit="run", disable=not progress,
              file=sys.stderr, dynamic_ncols=True) as bar:
        for result in iter_results(task, params, todo, workers=workers, backend=backend,
                                   address=address):
            raise_if_interrupted()  # a Ctrl-C that a finalizer swallowed (kac_gym.benchmarks.interrupts)
            record(result)
            ran += 1
            worker_load_s += result.compile_s
            bar.update(1)
    if kernels:
        kernels["worker_load_s"] = round(worker_load_s, 3)
    log.info("%s: %d runs in %.1f s", desc, ran, time.perf_counter() - start)
    return JobsRun(ran=ran, kernels=kernels)


def _first_job_of_each(jobs: Iterator[Job], algos: Collection[str]) -> tuple[list[Job], Iterator[Job]]:
    """The first job of each algorithm in ``algos`` (job order), and the stream with nothing lost.

    Looks at most ``WARM_LOOKAHEAD`` jobs ahead (the job list is generated
    lazily; an algorithm not seen by then is simply not warmed up).
    """
    wanted = set(algos)
    if not wanted:
        return [], jobs
    first: dict[str, Job] = {}
    seen: list[Job] = []
    for job in itertools.islice(jobs, WARM_LOOKAHEAD):
        seen.append(job)
        if job.algo in wanted and job.algo not in first:
            first[job.algo] = job
            if len(first) == len(wanted):
                break
    return list(first.values()), itertools.chain(seen, jobs)


def _warm_up(jobs: list[Job], task: Task, params: dict, desc: str) -> tuple[list[RunResult], dict]:
    """Run ``jobs`` in this process; return their results and the kernels' compile times."""
    from kac_gym.jit import CompileWatch

    def announce() -> None:
        log.info("%s: compiling numba kernels (first run after install or a kernel edit; "
                 "cached on disk for later runs) ...", desc)

    results: list[RunResult] = []
    with CompileWatch(on_first=announce) as watch:
        for job in jobs:
            results.append(task(job, params))
    load_s = sum(result.compile_s for result in results)
    if watch.compiled:
        log.info("%s: compiled numba kernels in %.1f s (%d algorithm(s); not in wall_s)",
                 desc, watch.compile_s, len(jobs))
    return results, {"compiled": watch.compiled, "compile_s": round(watch.compile_s, 3),
                     "warmup_load_s": round(load_s, 3)}


# ----------------------------------------------------------------------------- backends


#: the only interface a local Ray cluster listens on
LOCALHOST = "127.0.0.1"

#: jobs submitted ahead per worker (the job list is consumed lazily)
IN_FLIGHT_PER_WORKER = 2

SINGLE_THREAD_ENV = {
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "NUMBA_NUM_THREADS": "1",
}


def default_workers() -> int:
    """Number of cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def init_worker() -> None:
    """Worker start-up: one thread, ignore Ctrl-C (the parent handles it)."""
    os.environ.update(SINGLE_THREAD_ENV)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    import kac_gym  # noqa: F401  registers the envs once per worker


def iter_results(task: Task, params: dict, jobs: Iterable[Job], *, workers: int = 1,
                 backend: str = "local", address: str | None = None) -> Iterator[RunResult]:
    """Run ``task(job, params)`` for every job; yield results as they finish.

    ``jobs`` is consumed lazily: at most ``IN_FLIGHT_PER_WORKER`` jobs per
    worker are submitted ahead, so a huge job list is never built.
    """
    jobs = iter(jobs)
    head = list(itertools.islice(jobs, 2))
    if not head:
        return iter(())
    jobs = itertools.chain(head, jobs)
    if backend == "ray":
        return _iter_ray(task, params, jobs, workers, address)
    if workers <= 1 or len(head) == 1:
        return (task(job, params) for job in jobs)
    return _iter_process_pool(task, params, jobs, workers)


def _pool_context():
    """forkserver where available (fast, no inherited threads), else spawn."""
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


@contextlib.contextmanager
def _sigint_blocked():
    """Defer Ctrl-C while the block runs: a SIGINT meanwhile is acted on right after it.

    Two things, because either alone leaves a gap:

    - SIGINT is blocked in this thread (``pthread_sigmask``). Processes
      started inside inherit the mask (fork and exec keep it), so Ctrl-C,
      which the terminal sends to the whole process group, can not interrupt
      a half-started forkserver or worker (a ``KeyboardInterrupt`` traceback
      from its ``site`` import);
    - Python's SIGINT handler is replaced by one that only records the
      signal: another thread of this process that does not block SIGINT may
      receive it, and Python would then raise ``KeyboardInterrupt`` in the
      middle of the pool's own start-up code (between a worker's fork and
      its registration: the worker is never stopped, and fails later).

    On exit the mask and the handler are restored and a recorded SIGINT is
    passed to the previous handler (``KeyboardInterrupt`` by default). Only
    in the main thread, where Python handles signals.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT}) if hasattr(signal, "pthread_sigmask") else None
    try:
        yield
    finally:
        if mask is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)  # a pending SIGINT is recorded now
        signal.signal(signal.SIGINT, previous)
        if caught and callable(previous):
            previous(signal.SIGINT, None)


def _start_pool_helpers(context) -> None:
    """Start multiprocessing's resource tracker and forkserver with SIGINT blocked (they keep it).

    Both are long-lived helper processes started on first use; a Ctrl-C
    during their start-up printed a traceback ("Failed to import the site
    module ... KeyboardInterrupt"), and one interrupted inside the pool's
    start-up code could leave the pool's threads waiting at exit.
    """
    from multiprocessing import resource_tracker

    # first, and outside the block: it blocks SIGINT itself while it spawns the
    # tracker, then *unblocks* it (not restores), which would end our block
    resource_tracker.ensure_running()
    if context.get_start_method() == "forkserver":
        from multiprocessing import forkserver

        with _sigint_blocked():  # the forkserver's site import and preload, and its forks
            forkserver.ensure_running()


def _iter_process_pool(task, params, jobs, workers) -> Iterator[RunResult]:
    """A ``ProcessPoolExecutor`` of ``workers`` processes, reused for all jobs.

    Ctrl-C: the helpers and the workers start with SIGINT blocked
    (:func:`_start_pool_helpers`, each ``submit``, which may start a worker,
    runs in :func:`_sigint_blocked`); workers then ignore it (``init_worker``).
    So the parent alone gets the ``KeyboardInterrupt``, outside the pool's
    own start-up code, and stops the pool (:func:`_terminate_pool`).
    """
    context = _pool_context()
    _start_pool_helpers(context)
    with _sigint_blocked():
        executor = ProcessPoolExecutor(max_workers=workers, mp_context=context,
                                       initializer=init_worker)
    try:
        pending = set()
        for job in itertools.chain(jobs, [None]):
            if job is not None:
                with _sigint_blocked():
                    future = executor.submit(task, job, params)
                pending.add(future)
                if len(pending) < IN_FLIGHT_PER_WORKER * workers:
                    continue
            while pending and (job is None or len(pending) >= IN_FLIGHT_PER_WORKER * workers):
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    yield future.result()
    except BaseException:
        _terminate_pool(executor)
        raise
    else:
        executor.shutdown(wait=True)


def _terminate_pool(executor: ProcessPoolExecutor) -> None:
    """Stop the pool's processes now (Ctrl-C, error, or the consumer stopped)."""
    if hasattr(executor, "terminate_workers"):  # Python >= 3.14
        executor.terminate_workers()
        return
    processes = list((getattr(executor, "_processes", None) or {}).values())
    call_queue = getattr(executor, "_call_queue", None)
    if call_queue is not None:  # its feeder thread may block on a pipe no worker reads: do not
        call_queue.cancel_join_thread()  # wait for it at exit (the ~1 in 6 hang after Ctrl-C)
    executor.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(timeout=5)
    manager = getattr(executor, "_executor_manager_thread", None)
    if manager is not None:  # it ends once it sees the workers gone; do not leave it for exit
        manager.join(timeout=5)


def _ray_runtime_env() -> dict:
    """Make this checkout of kac_gym importable in Ray workers of a local cluster."""
    package_parent = str(Path(__file__).resolve().parents[2])
    paths = [package_parent, *filter(None, os.environ.get("PYTHONPATH", "").split(os.pathsep))]
    return {"env_vars": {"PYTHONPATH": os.pathsep.join(dict.fromkeys(paths)),
                         **SINGLE_THREAD_ENV}}


def _ray_call(task, params, job):
    """Body of the Ray task (module level, so Ray pickles it by reference)."""
    init_worker()
    return task(job, params)


#: Ray's switch of the node address: on (Linux's default), Ray replaces a loopback
#: ``_node_ip_address`` by the machine's routable address
#: (``ray._private.services.resolve_ip_for_localhost``), and its servers listen there and on
#: ``*``; off, the node address stays 127.0.0.1 and every server binds it
RAY_CLUSTER_SWITCH = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"


def _ray_loopback_only():
    """Make a local Ray instance keep 127.0.0.1 as its node address; returns the undo function.

    Sets ``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`` for the processes Ray starts
    (GCS server, raylet, agents, workers read it) and, if Ray is already
    imported, the constant it was read into (the driver's own node-address
    resolution). A single-node instance needs no routable address.
    """
    previous_env = os.environ.get(RAY_CLUSTER_SWITCH)
    os.environ[RAY_CLUSTER_SWITCH] = "0"
    constants = sys.modules.get("ray._private.ray_constants")
    previous_constant = getattr(constants, "ENABLE_RAY_CLUSTER", None)
    if constants is not None:
        constants.ENABLE_RAY_CLUSTER = False

    def restore() -> None:
        if previous_env is None:
            os.environ.pop(RAY_CLUSTER_SWITCH, None)
        else:
            os.environ[RAY_CLUSTER_SWITCH] = previous_env
        if constants is not None:
            constants.ENABLE_RAY_CLUSTER = previous_constant

    return restore


def _iter_ray(task, params, jobs, workers, address) -> Iterator[RunResult]:
    """Ray tasks, one CPU each; a local cluster of ``workers`` CPUs unless ``address``.

    A local cluster listens on 127.0.0.1 only: no dashboard
    (``include_dashboard=False``), node address 127.0.0.1
    (``_node_ip_address``, kept by :func:`_ray_loopback_only`), so the GCS
    server, the raylet, the dashboard agent, the runtime-env agent, the
    driver's and the workers' gRPC servers all bind 127.0.0.1 (tested with
    the sockets they open). At most ``IN_FLIGHT_PER_WORKER`` tasks per worker
    are submitted ahead.
    """
    restore = _ray_loopback_only() if not address else (lambda: None)
    import ray

    started_here = not ray.is_initialized()
    if started_here:
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(num_cpus=max(1, workers), include_dashboard=False, log_to_driver=False,
                     runtime_env=_ray_runtime_env(), _node_ip_address=LOCALHOST)
    remote = ray.remote(num_cpus=1, max_retries=0)(_ray_call)
    pending = []
    try:
        for job in itertools.chain(jobs, [None]):
            if job is not None:
                pending.append(remote.remote(task, params, job))
                if len(pending) < IN_FLIGHT_PER_WORKER * max(1, workers):
                    continue
            while pending and (job is None or len(pending) >= IN_FLIGHT_PER_WORKER * max(1, workers)):
                done, pending = ray.wait(pending, num_returns=1)
                for ref in done:
                    yield ray.get(ref)
    except BaseException:
        for ref in pending:
            ray.cancel(ref, force=True)
        raise
    finally:
        if started_here:
            ray.shutdown()
        restore()
