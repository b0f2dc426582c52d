"""Where the tasks of a study run: in this process, in local worker processes, or on a Dask cluster.

Every study submits plain module-level task functions to a :class:`concurrent.futures.Executor`, so any executor
works: :class:`SerialExecutor` (the default), a :class:`~concurrent.futures.ProcessPoolExecutor`
(``--workers N``) or the executor of a ``dask.distributed`` client (``--scheduler ADDRESS``,
``Client(address).get_executor()``). A task's result depends only on its arguments (each carries its own
exploration seed), so the rows are the same whatever runs them and in whatever order they finish.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from typing import Any

from ..errors import ComputationError, SptoolboxError

__all__ = ["SerialExecutor", "StudyError", "open_executor", "run_tasks", "describe_executor"]


class StudyError(SptoolboxError, ValueError):
    """Bad study arguments: an empty sweep, a non-positive value, a missing optional dependency (CLI exit 2)."""


class SerialExecutor(Executor):
    """Runs each task when it is submitted, in the calling process (the default executor).

    Examples
    --------
    >>> with SerialExecutor() as ex:
    ...     ex.submit(pow, 2, 10).result()
    1024
    """

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future[Any]:
        future: Future[Any] = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except (KeyboardInterrupt, SystemExit):
            raise
        except BaseException as exc:  # the caller reads it from the future, as with any executor
            future.set_exception(exc)
        return future


def _process_context() -> Any:
    # forkserver (spawn where it is missing) rather than fork: the parent may hold threads (a progress bar,
    # a Dask client), and forking a threaded process can deadlock the child.
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


# Seconds to wait for a Dask scheduler to answer before giving up.
SCHEDULER_TIMEOUT = 10.0


@contextmanager
def open_executor(workers: int | None = None, scheduler: str | None = None, *,
                  timeout: float | None = None) -> Iterator[Executor]:
    """The executor for ``--workers`` / ``--scheduler``, shut down on exit.

    Parameters
    ----------
    workers : int, optional
        Local worker processes; ``None`` or 1 runs serially in this process.
    scheduler : str, optional
        Address of a running ``dask.distributed`` scheduler (e.g. ``tcp://10.0.0.5:8786``); takes precedence
        over ``workers`` (the cluster's workers run the tasks).
    timeout : float, optional
        Seconds to wait for the scheduler to answer (default :data:`SCHEDULER_TIMEOUT`, 10 s).

    Yields
    ------
    concurrent.futures.Executor

    Raises
    ------
    StudyError
        ``workers < 1``, or ``scheduler`` given without ``dask.distributed`` installed.
    ComputationError
        The scheduler cannot be reached.
    """
    if workers is not None and workers < 1:
        raise StudyError(f"workers must be a positive integer; got {workers!r}")
    if scheduler is not None:
        try:
            from dask.distributed import Client
        except ImportError:
            raise StudyError("--scheduler needs dask.distributed: pip install 'sptoolbox[dask]'") from None
        try:
            client = Client(scheduler, timeout=SCHEDULER_TIMEOUT if timeout is None else timeout)
        except (OSError, TimeoutError) as exc:
            raise ComputationError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
        try:
            # pure=False: every submitted task runs (Dask would otherwise share results of equal arguments).
            with client.get_executor(pure=False) as ex:
                yield ex
        finally:
            client.close()
        return
    if workers is None or workers == 1:
        with SerialExecutor() as ex:
            yield ex
        return
    ex = ProcessPoolExecutor(max_workers=workers, mp_context=_process_context())
    try:
        yield ex
    except BaseException:
        # Interrupted (Ctrl-C, SIGTERM) or failed: do not wait for the queued tasks, and end the workers, which would
        # otherwise outlive this process (blocked on their task queue, holding the caller's pipes).
        _stop_pool(ex)
        raise
    ex.shutdown(wait=True)


def _stop_pool(ex: ProcessPoolExecutor, grace: float = 5.0) -> None:
    """Cancel what has not started, terminate the worker processes, and reap them."""
    processes = list((getattr(ex, "_processes", None) or {}).values())
    ex.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        with contextlib.suppress(Exception):
            proc.terminate()
    for proc in processes:
        with contextlib.suppress(Exception):
            proc.join(grace)
            if proc.is_alive():
                proc.kill()


def describe_executor(executor: Executor) -> str:
    """A short name of an executor for reports (``serial``, ``processes(2)``, ``dask``...)."""
    if isinstance(executor, SerialExecutor):
        return "serial"
    if isinstance(executor, ProcessPoolExecutor):
        return f"processes({getattr(executor, '_max_workers', '?')})"
    module = type(executor).__module__
    if module.startswith("distributed") or module.startswith("dask"):
        return "dask"
    return type(executor).__name__


class _Progress:
    """Progress on stderr: tqdm if installed, else rich, else plain ``desc: k/total`` lines; silent when disabled.

    ``enabled=None`` shows progress only on a terminal; ``True`` always (the plain lines are the fallback when
    neither optional package is installed, so asking for progress never silently gives none).
    """

    def __init__(self, total: int, enabled: bool | None, desc: str) -> None:
        self._bar: Any = None
        self._rich: Any = None
        self._plain: tuple[str, int] | None = None
        self._done = 0
        if enabled is False or total <= 0:
            return
        try:
            from tqdm import tqdm
        except ImportError:
            tqdm = None
        if tqdm is not None:
            # disable=None: tqdm hides itself when stderr is not a terminal (logs, CI, pipes).
            self._bar = tqdm(total=total, desc=desc, unit="task", file=sys.stderr,
                             disable=None if enabled is None else False, leave=False)
            return
        if enabled is None and not sys.stderr.isatty():
            return
        try:
            from rich.console import Console
            from rich.progress import Progress
        except ImportError:
            self._plain = (desc, total)
            return
        self._rich = Progress(console=Console(stderr=True), transient=True)
        self._rich.start()
        self._task = self._rich.add_task(desc, total=total)

    def advance(self) -> None:
        if self._bar is not None:
            self._bar.update(1)
        elif self._rich is not None:
            self._rich.advance(self._task)
        elif self._plain is not None:
            self._done += 1
            desc, total = self._plain
            print(f"{desc}: {self._done}/{total}", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
        elif self._rich is not None:
            self._rich.stop()


def run_tasks(fn: Callable[..., dict[str, Any]], tasks: Sequence[dict[str, Any]], executor: Executor | None = None,
              *, progress: bool | None = False, desc: str = "sweep") -> tuple[list[dict[str, Any]], float]:
    """Run ``fn(**task)`` for every task on ``executor`` and return the results in task order.

    A task that raises, or that the executor cannot run (a worker died, the arguments do not pickle), gives
    ``{"error": "<Type>: <message>"}`` in its place; the other results are kept.

    Parameters
    ----------
    fn : callable
        A module-level function (worker processes and Dask import it by name).
    tasks : sequence of dict
        Keyword arguments of each call.
    executor : concurrent.futures.Executor, optional
        Default: :class:`SerialExecutor`.
    progress : bool or None
        ``False``: silent; ``True``: a progress bar on stderr; ``None``: only when stderr is a terminal.
    desc : str
        Label of the progress bar.

    Returns
    -------
    results : list of dict
        One per task, in the order of ``tasks``.
    seconds : float
        Wall-clock time of the whole run.
    """
    executor = executor if executor is not None else SerialExecutor()
    t0 = time.perf_counter()
    bar = _Progress(len(tasks), progress, desc)
    results: list[dict[str, Any] | None] = [None] * len(tasks)
    try:
        if isinstance(executor, SerialExecutor):
            # Submitting runs the task at once: advance the bar task by task.
            for i, task in enumerate(tasks):
                try:
                    results[i] = executor.submit(fn, **task).result()
                except Exception as exc:
                    results[i] = {"error": _one_line(exc)}
                bar.advance()
            tasks = []
        futures: dict[Future[Any], int] = {}
        for i, task in enumerate(tasks):
            try:
                futures[executor.submit(fn, **task)] = i
            except Exception as exc:  # e.g. an argument that does not pickle, a closed client
                results[i] = {"error": _one_line(exc)}
                bar.advance()
        for future in as_completed(futures):
            i = futures[future]
            try:
                results[i] = future.result()
            except Exception as exc:
                results[i] = {"error": _one_line(exc)}
            bar.advance()
    finally:
        bar.close()
    return [r if r is not None else {"error": "task produced no result"} for r in results], time.perf_counter() - t0


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__
