"""Studies: lists of independent run specifications handed to an executor.

A study is a list of :class:`RunSpec`; each is flown by :func:`execute_run` in whatever
executor is given (anything with the ``concurrent.futures.Executor`` interface: local
processes by default, or e.g. ``dask.distributed.Client(...).get_executor()`` for a
cluster) and leaves its own directory ``runs/RUN_ID/`` with ``summary.json`` and a
decimated ``history.csv``. Finished runs are kept and skipped when the study is started
again; an interrupted study loses nothing that had finished.
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, TextIO

from jsbsim_bridge.errors import AfcsimError

STUDY_HISTORY_RATE_HZ = 10.0
"""Rate of the histories a study keeps per run (the full 120 Hz would be ~15 MB a run)."""

AFC_CUT_INS_PSIG = (30.0, 60.0, 120.0, 180.0)
"""The spec's cut-in pressures."""

AFC_METERINGS = ("SVM", "EAM", "VAM")

AFC_MANEUVERS = ("max-roll", "slalom", "slalom-compressor-off")

DUTY_SWEEP_PSIG = tuple(float(p) for p in range(30, 181, 15))
"""The finer cut-in sweep of the duty cycle (max-roll maneuver)."""


@dataclass(frozen=True, kw_only=True)
class RunSpec:
    """One run of a study: a maneuver flown with one metering and cut-in pressure."""

    maneuver: str
    metering: str
    cut_in_psig: float

    @property
    def run_id(self) -> str:
        """Directory name of the run."""
        return f"{self.maneuver}_{self.metering}_{self.cut_in_psig:05.1f}psig"


def afc_study_specs(
    *, cut_ins: Sequence[float] = AFC_CUT_INS_PSIG, sweep: Sequence[float] = DUTY_SWEEP_PSIG
) -> list[RunSpec]:
    """Every metering x cut-in x maneuver, plus the finer duty-cycle sweep (max roll)."""
    specs = [
        RunSpec(maneuver=m, metering=me, cut_in_psig=c)
        for m in AFC_MANEUVERS
        for me in AFC_METERINGS
        for c in cut_ins
    ]
    seen = {s.run_id for s in specs}
    for me in AFC_METERINGS:
        for c in sweep:
            s = RunSpec(maneuver="max-roll", metering=me, cut_in_psig=c)
            if s.run_id not in seen:
                specs.append(s)
                seen.add(s.run_id)
    return specs


def execute_run(spec: RunSpec, out_root: str) -> dict[str, Any]:
    """Fly one run unless its results already exist; return its summary.

    A top-level function so that process and cluster executors can pickle it. The run's
    files are written only when it has finished (each atomically), so an interrupted run
    leaves nothing that would be mistaken for a finished one.
    """
    from jsbsim_bridge.flight import fly_script, resolve_script, write_afc_run

    run_dir = Path(out_root) / "runs" / spec.run_id
    done = run_dir / "summary.json"
    if done.is_file():
        try:
            summary = json.loads(done.read_text())
        except json.JSONDecodeError:
            summary = {}
        if summary.get("spec") == asdict(spec):
            summary["skipped"] = True
            return summary
    name, script = resolve_script(spec.maneuver)
    run = fly_script(script, maneuver=name, metering=spec.metering, cut_in_psig=spec.cut_in_psig)
    summary = write_afc_run(
        run, run_dir, decimate_hz=STUDY_HISTORY_RATE_HZ, extra={"spec": asdict(spec)}
    )
    summary["skipped"] = False
    return summary


class Progress:
    """A one-line text progress bar on a stream (a plain line per run when not a tty)."""

    def __init__(self, total: int, stream: TextIO = sys.stderr) -> None:
        self.total, self.done, self.stream = total, 0, stream
        self.start = time.perf_counter()
        self.tty = stream.isatty()

    def update(self, label: str) -> None:
        """One more run finished."""
        self.done += 1
        width = 30
        filled = int(width * self.done / max(self.total, 1))
        elapsed = time.perf_counter() - self.start
        line = (
            f"[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} "
            f"{elapsed:5.0f} s  {label}"
        )
        if self.tty:
            self.stream.write("\r" + line[:110].ljust(110))
            if self.done == self.total:
                self.stream.write("\n")
        else:
            self.stream.write(line + "\n")
        self.stream.flush()


def run_specs(
    specs: Iterable[RunSpec],
    out_root: Path,
    *,
    jobs: int = 2,
    executor: cf.Executor | None = None,
    progress: Callable[[int], Progress] | None = None,
) -> list[dict[str, Any]]:
    """Execute ``specs`` in parallel; return their summaries in the order given.

    Parameters
    ----------
    jobs
        Worker processes of the default local executor.
    executor
        Any ``concurrent.futures.Executor``; it is not shut down here.

    Raises
    ------
    AfcsimError
        A run failed (its name and reason); the runs that finished are kept.
    KeyboardInterrupt
        Pending runs are cancelled; finished ones are kept on disk.
    """
    specs = list(specs)
    out_root.mkdir(parents=True, exist_ok=True)
    bar = (progress or (lambda n: Progress(n)))(len(specs))
    own = executor is None
    pool = cf.ProcessPoolExecutor(max_workers=jobs) if own else executor
    assert pool is not None
    results: dict[str, dict[str, Any]] = {}
    try:
        futures = {pool.submit(execute_run, s, str(out_root)): s for s in specs}
        for fut in cf.as_completed(futures):
            spec = futures[fut]
            try:
                summary = fut.result()
            except AfcsimError as exc:
                raise AfcsimError(f"run {spec.run_id} failed: {exc}") from None
            results[spec.run_id] = summary
            tag = "kept" if summary.get("skipped") else summary.get("status", "?")
            bar.update(f"{spec.run_id} {tag}")
    except BaseException:
        if own:
            pool.shutdown(wait=False, cancel_futures=True)
        raise
    if own:
        pool.shutdown()
    return [results[s.run_id] for s in specs]
