"""Where a study's points are solved: in this process, a process pool or a Dask cluster.

:func:`open_executor` gives a :class:`concurrent.futures.Executor` for the study driver
(:mod:`rotoropt.study.driver`) to submit one-point tasks to
(:func:`rotoropt.study.points.solve_study_point`): ``serial`` (:class:`SerialExecutor`),
``process`` (a spawn-context :class:`~concurrent.futures.ProcessPoolExecutor` whose
workers leave Ctrl-C to the parent) or ``dask`` (:mod:`dask.distributed`, on a given
scheduler or a loopback ``LocalCluster``).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import multiprocessing
import signal

from rotoropt.errors import InputError
from rotoropt.study.spec import EXECUTORS

__all__ = ["SerialExecutor", "one_line", "open_executor", "require_dask"]


def one_line(exc: BaseException) -> str:
    """An exception's message on one line (its type's name if it has none)."""
    return " ".join(str(exc).split()) or type(exc).__name__


class SerialExecutor(cf.Executor):
    """Runs each task at submit, in this process (a KeyboardInterrupt propagates)."""

    def submit(self, fn, /, *args, **kwargs):
        f: cf.Future = cf.Future()
        try:
            f.set_result(fn(*args, **kwargs))
        except Exception as exc:  # noqa: BLE001 - handed to the future like a pool does
            f.set_exception(exc)
        return f


def _ignore_sigint() -> None:
    """Pool workers leave Ctrl-C to the parent (which stores what finished, then stops)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def require_dask() -> None:
    """Refuse the dask executor, before any work, where dask.distributed is not installed."""
    try:
        import dask.distributed  # noqa: F401
    except ImportError as exc:
        raise InputError("the dask executor needs dask.distributed: pip install -e .[dask] "
                         "(or pip install dask distributed)", field="executor",
                         value="dask") from exc


@contextlib.contextmanager
def open_executor(kind: str, workers: int, scheduler: str | None = None):
    """A concurrent.futures executor: serial, a spawn process pool or Dask distributed."""
    if kind == "serial":
        yield SerialExecutor()
        return
    if kind == "process":
        ctx = multiprocessing.get_context("spawn")
        ex = cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                                    initializer=_ignore_sigint)
        try:
            yield ex
        finally:
            ex.shutdown(wait=True, cancel_futures=True)
        return
    if kind == "dask":
        require_dask()
        from dask.distributed import Client, LocalCluster
        cluster = None
        if scheduler:
            try:
                client = Client(scheduler, timeout="10s")
            except (Exception, MemoryError) as exc:  # noqa: BLE001 - a refused connection,
                # a timeout, or a server that is not Dask's (its reply read as a 3 EiB frame)
                raise InputError(f"cannot reach the Dask scheduler ({one_line(exc)[:200]})",
                                 field="scheduler", value=scheduler) from None
        else:
            # loopback only: scheduler, workers and the (status) HTTP server on 127.0.0.1
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", dashboard_address="127.0.0.1:0")
            client = Client(cluster)
        try:
            yield client.get_executor(pure=False)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
        return
    raise InputError(f"unknown executor; known: {', '.join(EXECUTORS)}", field="executor",
                     value=kind)
