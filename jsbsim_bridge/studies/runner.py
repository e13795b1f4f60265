"""The shared machinery of studies: run specifications handed to an executor, resumably.

A study is a list of run specifications (frozen dataclasses, each with a ``run_id``) and a
module-level run function ``execute(spec, run_dir) -> summary`` that writes the run's
files into its own folder ``runs/RUN_ID/``, ``summary.json`` last and holding the spec
(``"spec": spec_record(spec)``). :func:`run_study` hands the runs to any
``concurrent.futures.Executor`` (local processes by default, or a cluster's, e.g.
``dask.distributed.Client(...).get_executor()``); everything it submits is picklable.

A run counts as finished only when its ``summary.json`` is readable, names the same spec
and has a final status (not ``interrupted`` or ``failed``). Everything else in a run's
folder is a broken attempt: it is removed, and the run is flown again, when the study
starts and as soon as a run fails or is interrupted. So at every moment the finished runs
on disk are exactly the runs a resumed study keeps.

Ctrl-C: the study stops its runs (each worker stops at its next step and removes what its
run had written), flies nothing more, and reports how many runs are finished on disk. The
workers ignore SIGINT between runs (no tracebacks from idle workers) and, during a run,
also watch a stop file in the study folder, so workers that the terminal's Ctrl-C does not
reach (another process group, a cluster) stop too.

The output folder is locked (:func:`jsbsim_bridge.flights.output.claim_folder`) by the
caller for as long as the study writes to it.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import dataclasses
import json
import os
import shutil
import signal
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, TextIO

from jsbsim_bridge.errors import AfcsimError

RUNS = "runs"
"""The folder, inside the study folder, that holds one folder per run."""

STOP_FILE = ".afcsim-stop"
"""Created in the study folder when the study is stopping; workers watch for it."""

UNFINISHED_STATUSES = frozenset({"interrupted", "failed"})
"""Summary statuses that do not make a run finished."""

STOP_POLL_S = 0.25
"""How often a running worker looks for the stop file [s]."""

STOP_WAIT_S = 60.0
"""How long a stopping study waits for its running runs to end [s]."""

Execute = Callable[[Any, str], Mapping[str, Any]]
"""A study's run function: ``execute(spec, run_dir) -> summary``."""


def spec_record(spec: Any) -> dict[str, Any]:
    """The spec as it is stored in (and compared with) a run's ``summary.json``."""
    return json.loads(json.dumps(dataclasses.asdict(spec)))


@dataclasses.dataclass(frozen=True, kw_only=True)
class RunResult:
    """What became of one run of a study.

    Attributes
    ----------
    run_id
        The run's folder name.
    state
        ``finished`` (flown now), ``kept`` (finished before, not flown again),
        ``failed``, ``interrupted`` or ``not started``.
    summary
        The run's summary when it is finished or kept, else None.
    error
        Why it failed (one line).
    """

    run_id: str
    state: str
    summary: Mapping[str, Any] | None = None
    error: str = ""

    @property
    def done(self) -> bool:
        """Finished now or before: its summary and files are on disk."""
        return self.state in ("finished", "kept")


@dataclasses.dataclass(frozen=True, kw_only=True)
class StudyResult:
    """The runs of a study in the order of the specifications, and how it ended."""

    results: tuple[RunResult, ...]
    interrupted: bool

    def count(self, *states: str) -> int:
        """How many runs are in one of ``states``."""
        return sum(1 for r in self.results if r.state in states)

    @property
    def missing(self) -> list[RunResult]:
        """The runs without results: failed, interrupted or not started."""
        return [r for r in self.results if not r.done]


def read_finished(run_dir: Path, spec: Any) -> dict[str, Any] | None:
    """The summary of a finished run of ``spec`` in ``run_dir``; None if it is not one."""
    try:
        summary = json.loads((run_dir / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(summary, dict) or summary.get("spec") != spec_record(spec):
        return None
    if summary.get("status") in UNFINISHED_STATUSES or "status" not in summary:
        return None
    return summary


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    elif path.exists() or path.is_symlink():
        path.unlink(missing_ok=True)


def _ignore_sigint() -> None:
    """Worker initializer: Ctrl-C reaches a worker only while it flies a run."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


STOP_SIGNAL = getattr(signal, "SIGUSR2", signal.SIGINT)
"""The signal a worker's stop-file watcher raises ``KeyboardInterrupt`` with (its own, so
that stopping works whatever the terminal's SIGINT is set to)."""


@contextlib.contextmanager
def _interruptible(stop_file: Path, *, sigint: bool) -> Iterator[None]:
    """Let the stop file appearing, and Ctrl-C if ``sigint`` (the study's own process
    takes it), interrupt the code inside with a ``KeyboardInterrupt``, in a process's main
    thread; elsewhere nothing changes."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    import _thread

    signals = (STOP_SIGNAL, signal.SIGINT) if sigint else (STOP_SIGNAL,)
    previous = {n: signal.signal(n, signal.default_int_handler) for n in signals}
    done = threading.Event()

    def watch() -> None:
        while not done.wait(STOP_POLL_S):
            if stop_file.exists():
                _thread.interrupt_main(STOP_SIGNAL)
                return

    watcher = threading.Thread(target=watch, name="afcsim-stop-watch", daemon=True)
    watcher.start()
    interrupted = False
    try:
        yield
    finally:
        done.set()
        watcher.join()
        for number, handler in previous.items():
            # signal.signal() first delivers a pending signal, without changing the handler.
            while True:
                try:
                    signal.signal(number, handler)
                    break
                except KeyboardInterrupt:
                    interrupted = True
    if interrupted:
        raise KeyboardInterrupt


def _run_one(
    execute: Execute, spec: Any, study_dir: str, stop_file: str, sigint: bool = True
) -> RunResult:
    """Fly one run in a worker; never leaves a broken run behind.

    Module-level so that process and cluster executors can pickle it. ``sigint``: Ctrl-C
    interrupts the run (as it does the study's own process; a study started with SIGINT
    ignored, as a background job is, ignores it in its workers too).
    """
    run_id = spec.run_id
    if Path(stop_file).exists():
        return RunResult(run_id=run_id, state="not started")
    run_dir = Path(study_dir) / RUNS / run_id
    _remove(run_dir)
    state, error = "finished", ""
    try:
        run_dir.mkdir(parents=True)
        with _interruptible(Path(stop_file), sigint=sigint):
            execute(spec, str(run_dir))
    except KeyboardInterrupt:
        state = "interrupted"
    except AfcsimError as exc:
        state, error = "failed", str(exc)
    except Exception as exc:  # a bug or a broken model: keep the study going, name it
        where = traceback.extract_tb(exc.__traceback__)[-1]
        error = f"{type(exc).__name__}: {exc} ({Path(where.filename).name}:{where.lineno})"
        state = "failed"
    summary = read_finished(run_dir, spec)
    if summary is not None:
        return RunResult(run_id=run_id, state="finished", summary=summary)
    _remove(run_dir)
    if state == "finished":
        state, error = "failed", "the run function wrote no finished summary.json"
    return RunResult(run_id=run_id, state=state, error=error)


class Progress:
    """The progress of a study on a stream, by tqdm: runs done, rate, remaining time.

    On a terminal, tqdm's bar with the last run's label; elsewhere (a log file, a pipe,
    CI) one plain line per run with the same figures, never a carriage return.
    """

    LINE = "{n_fmt}/{total_fmt} [{elapsed}<{remaining}, {rate_fmt}]"
    """The figures of a line: runs done of total, elapsed<remaining time, rate."""

    def __init__(self, total: int, stream: TextIO | None = None) -> None:
        from tqdm import tqdm

        self.total, self.done = total, 0
        self.stream = sys.stderr if stream is None else stream
        self.tty = self.stream.isatty()
        self.start = time.perf_counter()
        try:  # a terminal that does not know its width (0) would get an empty bar
            width = os.get_terminal_size(self.stream.fileno()).columns
        except (AttributeError, OSError, ValueError):
            width = 0
        self.bar = tqdm(
            total=total,
            file=self.stream,
            unit="run",
            dynamic_ncols=width > 0,
            ncols=None if width > 0 else 100,
            smoothing=0,  # runs of one study take alike: the mean rate since the start
            disable=not (self.tty and total),
        )

    def note(self, text: str) -> None:
        """A line of its own (above the bar, if any)."""
        if self.bar.disable:
            self.stream.write(text + "\n")
            self.stream.flush()
        else:
            self.bar.write(text, file=self.stream)

    def update(self, label: str) -> None:
        """One more run ended."""
        self.done += 1
        if not self.bar.disable:
            self.bar.set_postfix_str(label, refresh=False)
            self.bar.update()
            return
        from tqdm import tqdm

        elapsed = time.perf_counter() - self.start
        line = tqdm.format_meter(self.done, self.total, elapsed, unit="run", bar_format=self.LINE)
        self.stream.write(f"{line}  {label}\n")
        self.stream.flush()

    def close(self) -> None:
        """End the bar (also after an interruption)."""
        self.bar.close()


def run_study(
    specs: Iterable[Any],
    study_dir: Path,
    *,
    execute: Execute,
    jobs: int = 2,
    executor: cf.Executor | None = None,
    progress: Callable[[int], Any] | None = None,
) -> StudyResult:
    """Fly every run of ``specs`` that is not finished in ``study_dir``; keep the rest.

    Parameters
    ----------
    execute
        The study's module-level run function ``execute(spec, run_dir) -> summary`` (a
        ``functools.partial`` of one is fine).
    jobs
        Worker processes of the default local executor.
    executor
        Any ``concurrent.futures.Executor``; it is not shut down here.
    progress
        ``progress(number_of_runs_to_fly)`` returns an object with ``update(label)``,
        ``note(text)`` and ``close()``; a :class:`Progress` bar on stderr by default.

    Returns
    -------
    StudyResult
        Every run's result in the order of ``specs``; ``interrupted`` after Ctrl-C (the
        ``KeyboardInterrupt`` is not re-raised: the caller reports and exits).
    """
    specs = list(specs)
    ids = [s.run_id for s in specs]
    if len(set(ids)) != len(ids):
        raise ValueError("run ids of a study must be unique")
    runs = study_dir / RUNS
    runs.mkdir(parents=True, exist_ok=True)
    stop_file = study_dir / STOP_FILE
    stop_file.unlink(missing_ok=True)
    results: dict[str, RunResult] = {}
    todo = []
    for spec in specs:
        summary = read_finished(runs / spec.run_id, spec)
        if summary is not None:
            results[spec.run_id] = RunResult(run_id=spec.run_id, state="kept", summary=summary)
        else:
            _remove(runs / spec.run_id)  # a broken attempt of an earlier study
            todo.append(spec)
    bar = (progress or Progress)(len(todo))
    if results:
        bar.note(f"{len(results)} of {len(specs)} runs kept from before; flying {len(todo)}")
    strays = sorted(p.name for p in runs.iterdir() if p.name not in set(ids))
    if strays:
        listed = ", ".join(strays[:3]) + (", ..." if len(strays) > 3 else "")
        bar.note(
            f"{len(strays)} folders in {RUNS}/ are not runs of this study ({listed}); "
            "left alone and not reported"
        )
    own = executor is None and bool(todo)
    pool = cf.ProcessPoolExecutor(max_workers=jobs, initializer=_ignore_sigint) if own else executor
    futures: dict[cf.Future[RunResult], Any] = {}
    interrupted = False
    # Workers take Ctrl-C only if this process does (not when started as a background job).
    sigint = signal.getsignal(signal.SIGINT) is signal.default_int_handler
    try:
        if todo:
            assert pool is not None
            for spec in todo:
                args = (execute, spec, str(study_dir), str(stop_file), sigint)
                futures[pool.submit(_run_one, *args)] = spec
            for fut in cf.as_completed(futures):
                result = _result_of(fut, futures[fut])
                results[result.run_id] = result
                label = result.state if not result.error else f"failed: {result.error}"
                bar.update(f"{result.run_id} {label}")
    except KeyboardInterrupt:
        interrupted = True
        _stop(futures, stop_file, own_pool=pool if own else None)
    else:
        if own and pool is not None:
            pool.shutdown()
    finally:
        bar.close()
    if interrupted:
        for fut, spec in futures.items():
            if spec.run_id not in results or not results[spec.run_id].done:
                results[spec.run_id] = _settled(fut, spec, runs)
        if all(f.done() for f in futures):  # else a worker may still need to see it
            stop_file.unlink(missing_ok=True)
    return StudyResult(results=tuple(results[i] for i in ids), interrupted=interrupted)


def _result_of(fut: cf.Future[RunResult], spec: Any) -> RunResult:
    try:
        return fut.result()
    except cf.CancelledError:
        return RunResult(run_id=spec.run_id, state="not started")
    except BaseException as exc:  # the worker died (BrokenProcessPool), or the executor failed
        return RunResult(run_id=spec.run_id, state="failed", error=f"{type(exc).__name__}: {exc}")


def _settled(fut: cf.Future[RunResult], spec: Any, runs: Path) -> RunResult:
    """A run's result after a stop, taken from the disk: finished there, or nothing of
    it is left."""
    summary = read_finished(runs / spec.run_id, spec)
    if summary is not None:
        return RunResult(run_id=spec.run_id, state="finished", summary=summary)
    if not fut.done():  # still running after a second Ctrl-C: it cleans up after itself
        return RunResult(run_id=spec.run_id, state="interrupted")
    _remove(runs / spec.run_id)
    result = _result_of(fut, spec)
    if result.state in ("failed", "not started"):
        return result
    return RunResult(run_id=spec.run_id, state="interrupted")


def _stop(
    futures: Mapping[cf.Future[RunResult], Any],
    stop_file: Path,
    *,
    own_pool: cf.Executor | None,
) -> None:
    """Stop a study: nothing new starts, the running runs end (a second Ctrl-C stops
    waiting for them)."""
    try:
        stop_file.touch()
    except OSError:
        pass
    for fut in futures:
        fut.cancel()
    try:
        cf.wait(list(futures), timeout=STOP_WAIT_S)
        if own_pool is not None:
            own_pool.shutdown(wait=True, cancel_futures=True)
    except KeyboardInterrupt:
        if own_pool is not None:
            own_pool.shutdown(wait=False, cancel_futures=True)


def finished_on_disk(study_dir: Path, specs: Sequence[Any]) -> int:
    """How many of ``specs`` have a finished run in ``study_dir``."""
    runs = study_dir / RUNS
    return sum(1 for s in specs if read_finished(runs / s.run_id, s) is not None)
