"""Independent stages of a run side by side: worker processes behind a small graph of jobs (``--jobs``).

``Jobs(n).submit(fn, *args)`` returns a ``Job``; an argument that is itself a
``Job`` stands for that job's result, so a job starts only once the jobs it
takes are done.  With ``n == 1`` every job runs here, at once, in the order
submitted (an exception, Ctrl-C included, comes out of ``submit``).  With
``n > 1`` jobs run in ``n`` worker processes, each as soon as its inputs are
done (in the order submitted, among those ready); ``Job.result()`` waits.
``then(fn)`` jobs (cheap glue: one item of a result) always run here.

Arguments and results cross the process boundary pickled: configs and
models are dataclasses and NumPy arrays, which pickle bit for bit, and every
random stream a job draws comes from ``seeding.component_rng`` inside it, so
a job computes the same numbers in a worker as here.

Workers are started with the ``spawn`` method, not ``fork``: a fresh
interpreter inherits none of the parent's threads (tqdm's monitor, a BLAS
thread pool) nor the OpenGL context the scenes were rendered with; forking a
process that holds them is unsafe on macOS and deprecated for threaded
processes from Python 3.12, and ``spawn`` behaves the same on Linux, macOS
and Windows.  Its cost, importing the package once per worker (about a
second), is paid while the parent renders the scenes and trains the
localizer: the workers are started first.  As with any ``spawn`` pool, a
script that calls ``train_run(..., jobs=2)`` needs the usual
``if __name__ == "__main__":`` guard.

Workers ignore SIGINT (Ctrl-C reaches the whole process group; the parent
alone decides), and on Linux get SIGTERM if the parent dies.  ``close``
after an error or Ctrl-C terminates them, so none outlives the run.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any, Callable

#: beyond two processes a train gains little: the main actor, then the namer's episodes, run one after another
#: (more than half of a two-process train's time)
MAX_DEFAULT_JOBS = 2


def usable_cpus() -> int:
    """The CPUs this process may run on (its affinity where the system tells it)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def worker_progress(progress, jobs: "Jobs"):
    """What a job shows: the run's own progress here; in workers one line per finished stage (bars from
    several processes would overwrite each other), or nothing."""
    from actionwords.progress import Progress

    if not jobs.parallel:
        return progress
    return Progress("lines" if progress.enabled else False)


def default_jobs() -> int:
    """``train``'s default ``--jobs``: two processes, or one on a one-CPU machine."""
    return min(MAX_DEFAULT_JOBS, usable_cpus())


class Job:
    """A function call in a ``Jobs`` graph; ``result()`` waits for it (running what became ready meanwhile)."""

    def __init__(self, pool: "Jobs", fn: Callable, args: tuple, kwargs: dict, here: bool):
        self.pool, self.fn, self.args, self.kwargs, self.here = pool, fn, args, kwargs, here
        self.future: Future | None = None  # set when the job starts (here: a finished one)

    @property
    def inputs(self) -> list["Job"]:
        return [a for a in (*self.args, *self.kwargs.values()) if isinstance(a, Job)]

    def done(self) -> bool:
        return self.future is not None and self.future.done()

    def result(self) -> Any:
        return self.pool.wait(self)

    def then(self, fn: Callable[[Any], Any]) -> "Job":
        """``fn(this job's result)``, run here once this job is done."""
        return self.pool.submit_here(fn, self)


def resolve(value: Any) -> Any:
    """A ``Job``'s result (waiting for it), anything else as it is."""
    return value.result() if isinstance(value, Job) else value


class Jobs:
    """Runs jobs here (``n == 1``) or in ``n`` spawned worker processes; use as a context manager."""

    def __init__(self, n: int = 1, imports: tuple[str, ...] = ()):
        """``imports``: modules each worker imports before its first job (a config's ``world.task_modules``,
        which register tasks in the registry a job's env looks its verbs up in)."""
        if n < 1:
            raise ValueError(f"jobs must be >= 1, got {n}")
        self.n, self.imports = n, tuple(imports)
        self._waiting: list[Job] = []  # submitted, their inputs not all done
        self._running: set[Future] = set()
        self._executor: ProcessPoolExecutor | None = None
        self._workers: list[multiprocessing.Process] = []
        if n > 1:
            try:
                self._start()
            except BaseException:
                self.close(stop=True)  # no worker outlives a pool that failed to start
                raise

    @property
    def parallel(self) -> bool:
        return self._executor is not None

    def _start(self) -> None:
        ctx = multiprocessing.get_context("spawn")  # see the module's docstring
        before = set(multiprocessing.active_children())
        # a spawned child inherits an ignored SIGINT from its first instruction (Python then leaves it
        # ignored); the resource tracker starts with the executor, so it is made in this block too
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if _main_thread() else None
        try:
            self._executor = ProcessPoolExecutor(self.n, mp_context=ctx, initializer=_worker_init,
                                                 initargs=(os.getpid(), self.imports))
            # one warm-up job per worker: each submit with no idle worker starts one, so all n start now
            warm = [self._executor.submit(_warm_up) for _ in range(self.n)]
        finally:
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
        self._running.update(warm)
        self._workers = [p for p in multiprocessing.active_children() if p not in before]

    # ------------------------------------------------------------------ submitting
    def submit(self, fn: Callable, *args, **kwargs) -> Job:
        """``fn(*args, **kwargs)`` in a worker (here, at once, with one job), ``Job`` arguments resolved."""
        return self._add(Job(self, fn, args, kwargs, here=not self.parallel))

    def submit_here(self, fn: Callable, *args, **kwargs) -> Job:
        """``fn(*args, **kwargs)`` in this process, once its ``Job`` arguments are done."""
        return self._add(Job(self, fn, args, kwargs, here=True))

    def _add(self, job: Job) -> Job:
        self._waiting.append(job)
        self._start_ready()
        return job

    def _start_ready(self) -> None:
        """Start every waiting job whose inputs are done, in the order submitted (and those they make ready)."""
        started = True
        while started:
            started = False
            for job in list(self._waiting):
                inputs = job.inputs
                if not all(j.done() for j in inputs):
                    continue
                self._waiting.remove(job)
                started = True
                failed = next((j.future for j in inputs if j.future.cancelled() or j.future.exception()), None)
                if failed is not None:  # an input failed: this job fails with its error, without running
                    job.future = Future()
                    job.future.set_exception(failed.exception() if not failed.cancelled()
                                             else RuntimeError("an input job was cancelled"))
                    continue
                args = tuple(a.future.result() if isinstance(a, Job) else a for a in job.args)
                kwargs = {k: v.future.result() if isinstance(v, Job) else v for k, v in job.kwargs.items()}
                if job.here:
                    value = job.fn(*args, **kwargs)  # an exception propagates from here, at once
                    job.future = Future()
                    job.future.set_result(value)
                else:
                    job.future = self._executor.submit(job.fn, *args, **kwargs)
                    self._running.add(job.future)

    # ------------------------------------------------------------------ waiting
    def wait(self, job: Job) -> Any:
        """``job``'s result (its exception raised), starting the jobs that become ready meanwhile."""
        while True:
            self._start_ready()
            if job.done():
                return job.future.result()
            self._running = {f for f in self._running if not f.done()}
            if not self._running:
                raise RuntimeError("a job waits for inputs that can never be done")
            wait(self._running, return_when=FIRST_COMPLETED)

    # ------------------------------------------------------------------ ending
    def close(self, stop: bool = False) -> None:
        """Shut the workers down: after the jobs end, or (``stop``) at once, terminating them."""
        if self._executor is None:
            return
        executor, self._executor = self._executor, None
        self._waiting.clear()
        if stop:
            for f in self._running:
                f.cancel()
            for p in self._workers:
                if p.is_alive():
                    p.terminate()
            for p in self._workers:
                p.join(5)
                if p.is_alive():
                    p.kill()
                    p.join()
        executor.shutdown(wait=True, cancel_futures=True)
        self._running.clear()

    def __enter__(self) -> "Jobs":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close(stop=exc_type is not None)


def _main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


def _worker_init(parent: int, imports: tuple[str, ...]) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent ends the workers (Ctrl-C reaches them too)
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            ctypes.CDLL(None).prctl(1, int(signal.SIGTERM), 0, 0, 0)  # PR_SET_PDEATHSIG: end with the parent
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:  # the parent died before the line above
        os._exit(1)
    import importlib

    for name in imports:
        importlib.import_module(name)


def _warm_up() -> None:
    """Import what the jobs need while the parent is busy with the localizer."""
    import actionwords.experiment.train  # noqa: F401
