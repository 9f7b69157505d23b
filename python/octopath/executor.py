"""Where the embarrassingly parallel work runs: a local process pool or a Ray cluster.

Simulation (one task per episode), the dataset build (one task per recording) and, on a
cluster, the open-loop evaluation (one task per group of methods) are independent per item, so
an :class:`Executor` maps a top-level function over jobs and returns the results **in job
order**, whatever order they finish in: a run is the same on one core, a pool or a cluster.
Every task writes its output atomically under the run folder, or returns it, so on several
machines that folder must be on storage every node sees (NFS or similar); finished items are
skipped on a rerun, on any executor.

- :class:`LocalExecutor` is today's pool: spawned processes (polars' and rayon's thread pools
  do not survive a fork), or the calling process for one worker or one job. Its workers end
  with the process that started them: a run killed (``SIGKILL``, a closed terminal) leaves no
  orphan still writing into the run folder that a rerun resumes.
- :class:`RayExecutor` submits Ray tasks (``pip install 'octopath[cluster]'``): to a running
  cluster at ``address``, or to a local one started on first use. A task whose worker process
  dies is retried (``max_retries``); an exception raised by the task itself is not, and is
  raised again here as itself.

The closed-loop drives are not distributed, and the open-loop evaluation only to a cluster:
they measure planning time (against the sensor's period), which sharing cores would change.
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

KINDS = ("local", "ray")
"""The executors :func:`make_executor` knows."""

RAY_HINT = "the Ray executor needs Ray: pip install 'octopath[cluster]'"


class Executor:
    """Maps a function over jobs (base class: runs them in the calling process)."""

    kind = "serial"

    def map(
        self,
        fn: Callable[[Any], Any],
        jobs: Sequence[Any],
        on_result: Callable[[int, Any], None] | None = None,
    ) -> list[Any]:
        """``[fn(job) for job in jobs]``; ``on_result(i, result)`` is called as each finishes
        (progress bars). ``fn`` must be a module-level function and ``jobs`` picklable."""
        out = []
        for i, job in enumerate(jobs):
            out.append(fn(job))
            if on_result is not None:
                on_result(i, out[-1])
        return out


PARENT_POLL_S = 0.2
"""How often a pool worker checks that the process that started it is alive (where the
kernel cannot be asked to tell it)."""


def _end_with_parent(parent: int) -> None:
    """A pool worker's initializer: the worker ends when process ``parent`` does.

    On Linux the kernel kills it at once (``prctl(PR_SET_PDEATHSIG, SIGKILL)``; the parent is
    checked again afterwards, as it may have died before). Elsewhere, and as a fallback, a
    daemon thread exits the worker once it has been re-parented."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes
            import signal

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # 1: PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="octopath-parent-watch", daemon=True).start()


class LocalExecutor(Executor):
    """A pool of ``workers`` spawned processes on this machine (default: one per CPU)."""

    kind = "local"

    def __init__(self, workers: int | None = None) -> None:
        if workers is not None and (not isinstance(workers, int) or workers < 1):
            raise ValueError(f"`workers` must be a whole number >= 1, got {workers!r}")
        self.workers = workers

    def map(
        self,
        fn: Callable[[Any], Any],
        jobs: Sequence[Any],
        on_result: Callable[[int, Any], None] | None = None,
    ) -> list[Any]:
        workers = min(self.workers or os.cpu_count() or 1, len(jobs))
        if workers <= 1:
            return super().map(fn, jobs, on_result)
        out: list[Any] = [None] * len(jobs)
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(workers, mp_context=ctx, initializer=_end_with_parent,
                                 initargs=(os.getpid(),)) as pool:  # fmt: skip
            futures = {pool.submit(fn, job): i for i, job in enumerate(jobs)}
            for fut in as_completed(futures):
                i = futures[fut]
                out[i] = fut.result()
                if on_result is not None:
                    on_result(i, out[i])
        return out


class RayExecutor(Executor):
    """Ray tasks, one per job, on the cluster at ``address`` (``"auto"``: the one this
    machine belongs to) or, with no address, on a local cluster of ``num_cpus`` CPUs started on
    first use. A task whose worker dies is run again, up to ``max_retries`` times."""

    kind = "ray"

    def __init__(
        self, address: str | None = None, num_cpus: int | None = None, max_retries: int = 3
    ) -> None:
        try:
            import ray
        except ImportError:
            raise ImportError(RAY_HINT) from None
        if num_cpus is not None and (not isinstance(num_cpus, int) or num_cpus < 1):
            raise ValueError(f"`num_cpus` must be a whole number >= 1, got {num_cpus!r}")
        if not isinstance(max_retries, int) or max_retries < 0:
            raise ValueError(f"`max_retries` must be a whole number >= 0, got {max_retries!r}")
        self.max_retries = max_retries
        if not ray.is_initialized():
            kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False,
                                      "logging_level": "ERROR"}  # fmt: skip
            if address is None:
                kwargs.update(num_cpus=num_cpus, _node_ip_address="127.0.0.1")
            ray.init(address=address, **kwargs)

    def map(
        self,
        fn: Callable[[Any], Any],
        jobs: Sequence[Any],
        on_result: Callable[[int, Any], None] | None = None,
    ) -> list[Any]:
        import ray

        if not jobs:
            return []
        task = ray.remote(max_retries=self.max_retries, num_cpus=1)(fn)
        refs = [task.remote(job) for job in jobs]
        index = {ref: i for i, ref in enumerate(refs)}
        out: list[Any] = [None] * len(jobs)
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                try:
                    value = ray.get(ref)
                except ray.exceptions.RayTaskError as e:  # the task's own error, as itself
                    raise e.as_instanceof_cause() from None
                out[index[ref]] = value
                if on_result is not None:
                    on_result(index[ref], value)
        return out


def make_executor(
    kind: str = "local", address: str | None = None, workers: int | None = None
) -> Executor:
    """The executor ``kind`` (:data:`KINDS`): ``local`` with ``workers`` processes, or
    ``ray`` on the cluster at ``address`` (a local one of ``workers`` CPUs without one)."""
    if kind == "local":
        if address is not None:
            raise ValueError("`address` is for the Ray executor (--executor ray)")
        return LocalExecutor(workers)
    if kind == "ray":
        return RayExecutor(address, num_cpus=workers)
    raise ValueError(f"executor must be one of {KINDS}, got {kind!r}")
