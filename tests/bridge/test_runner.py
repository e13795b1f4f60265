"""The shared study runner: a study never keeps a broken run.

A fake study (``cli_helpers.fake_execute``) makes runs that finish, fail, crash, are
interrupted or break while writing; the real study's Ctrl-C, resume and lock are tested
through the installed command in ``test_study.py``.
"""

from __future__ import annotations

import concurrent.futures as cf
import io
import json
import os
import re
import time
from dataclasses import dataclass
from pathlib import Path

import pytest
from cli_helpers import FakeSpec, fake_execute

from jsbsim_bridge.studies.runner import (
    RETRIES,
    RUNS,
    STOP_FILE,
    Progress,
    _ignore_sigint,
    _run_one,
    read_finished,
    run_study,
    spec_record,
)


class _Quiet:
    def __init__(self, n):
        self.lines = []

    def update(self, label):
        self.lines.append(label)

    def note(self, text):
        self.lines.append(text)

    def close(self):
        pass


def _run(specs, out, executor=None):
    with cf.ThreadPoolExecutor(max_workers=2) as ex:
        return run_study(specs, out, execute=fake_execute, executor=executor or ex, progress=_Quiet)


def test_failed_crashed_and_broken_runs_leave_nothing(tmp_path):
    specs = [
        FakeSpec(run_id="ok"),
        FakeSpec(run_id="fail", behaviour="fail"),
        FakeSpec(run_id="bug", behaviour="bug"),
        FakeSpec(run_id="partial", behaviour="partial"),
        FakeSpec(run_id="interrupt", behaviour="interrupt"),
    ]
    result = _run(specs, tmp_path)
    states = {r.run_id: r.state for r in result.results}
    assert states == {
        "ok": "finished",
        "fail": "failed",
        "bug": "failed",
        "partial": "failed",
        "interrupt": "interrupted",
    }
    errors = {r.run_id: r.error for r in result.results}
    assert errors["fail"] == "the model refused"
    assert errors["bug"].startswith("ZeroDivisionError: division by zero (cli_helpers.py:")
    assert [p.name for p in (tmp_path / RUNS).iterdir()] == ["ok"]
    assert not list(tmp_path.rglob("*.part"))
    assert [r.run_id for r in result.missing] == ["fail", "bug", "partial", "interrupt"]


def test_a_resume_keeps_finished_runs_and_flies_every_other_again(tmp_path):
    specs = [FakeSpec(run_id=n) for n in ("done", "interrupted", "truncated", "other", "stray")]
    runs = tmp_path / RUNS
    for s in specs:
        (runs / s.run_id).mkdir(parents=True)
    done = {"status": "completed", "spec": spec_record(specs[0])}
    (runs / "done" / "summary.json").write_text(json.dumps(done))
    # A run the old runner kept after Ctrl-C: it must not count as finished.
    interrupted = {"status": "interrupted", "spec": spec_record(specs[1])}
    (runs / "interrupted" / "summary.json").write_text(json.dumps(interrupted))
    (runs / "interrupted" / "history.csv.part").write_text("partial")
    (runs / "truncated" / "summary.json").write_text('{"status": "compl')
    other = {"status": "completed", "spec": {"run_id": "something else"}}
    (runs / "other" / "summary.json").write_text(json.dumps(other))
    (runs / "stray" / "history.csv").write_text("a history without a summary")
    (runs / "old_study_run").mkdir()  # not a run of this study: named, left alone
    before = (runs / "done" / "summary.json").read_bytes()

    with cf.ThreadPoolExecutor(max_workers=2) as ex:
        bar = _Quiet(0)
        result = run_study(
            specs, tmp_path, execute=fake_execute, executor=ex, progress=lambda n: bar
        )
    assert "1 folders in runs/ are not runs of this study (old_study_run)" in bar.lines[1]
    assert (runs / "old_study_run").is_dir()

    assert [r.state for r in result.results] == ["kept", *["finished"] * 4]
    assert (runs / "done" / "summary.json").read_bytes() == before
    for s in specs:
        assert read_finished(runs / s.run_id, s) is not None
    assert not list(tmp_path.rglob("*.part"))
    again = _run(specs, tmp_path)
    assert [r.state for r in again.results] == ["kept"] * 5


def _stopped(future, started, stop):
    """Once the run has written ``started``, create the stop file: the run's result and
    how long it took to stop [s]."""
    deadline = time.monotonic() + 30
    while not started.exists():
        assert time.monotonic() < deadline
        time.sleep(0.02)
    t0 = time.monotonic()
    stop.touch()
    result = future.result(timeout=10)
    return result, time.monotonic() - t0


def test_the_stop_file_interrupts_a_running_worker_and_no_queued_run_starts(tmp_path):
    """What Ctrl-C does to the workers, also where the terminal's signal does not reach
    them: the running run stops at once and removes its files; queued runs never start."""
    specs = [FakeSpec(run_id="long", behaviour="wait"), FakeSpec(run_id="queued")]
    (tmp_path / RUNS).mkdir()
    stop = tmp_path / STOP_FILE
    with cf.ProcessPoolExecutor(max_workers=1, initializer=_ignore_sigint) as pool:
        futures = [pool.submit(_run_one, fake_execute, s, str(tmp_path), str(stop)) for s in specs]
        first, took = _stopped(futures[0], tmp_path / RUNS / "long" / "history.csv", stop)
        second = futures[1].result(timeout=10)
    assert first.state == "interrupted" and took < 2.0
    assert second.state == "not started"
    assert not any((tmp_path / RUNS).iterdir())


def test_run_functions_and_specs_cross_process_boundaries(tmp_path):
    """Specs, the run wrapper and its results pickle (a cluster executor needs that)."""
    import pickle

    spec = FakeSpec(run_id="ok")
    for obj in (spec, fake_execute, _run_one):
        assert pickle.loads(pickle.dumps(obj)) is not None
    with cf.ProcessPoolExecutor(max_workers=1) as pool:
        result = run_study([spec], tmp_path, execute=fake_execute, executor=pool, progress=_Quiet)
    assert result.results[0].state == "finished"
    assert pickle.loads(pickle.dumps(result)) == result


# --- workers that die, threads, workers elsewhere, the progress display ------------------


@dataclass(frozen=True, kw_only=True)
class DyingSpec:
    """A run whose first ``deaths`` attempts kill their worker process, half written
    (``tally`` counts the attempts across processes)."""

    run_id: str
    deaths: int = 0
    tally: str = ""


def dying_execute(spec: DyingSpec, run_dir: str) -> dict[str, object]:
    from jsbsim_bridge.sim.recorder import write_json

    if spec.deaths:
        tally = Path(spec.tally)
        attempt = int(tally.read_text()) if tally.exists() else 0
        tally.write_text(str(attempt + 1))
        if attempt < spec.deaths:
            (Path(run_dir) / "history.csv").write_text("time_s\n0\n")
            os._exit(1)
    summary = {"status": "completed", "spec": spec_record(spec)}
    write_json(Path(run_dir) / "summary.json", summary)
    return summary


@pytest.mark.parametrize("deaths", [1, RETRIES + 1])
def test_a_local_worker_that_dies_costs_only_its_run(tmp_path, deaths):
    """The local pool stops every worker when one dies: the study flies the lost runs again
    in a new pool, the dying one at most RETRIES more times, and keeps nothing half
    written."""
    tally = tmp_path / "attempts"
    specs = [
        *(DyingSpec(run_id=f"ok{i}") for i in range(3)),
        DyingSpec(run_id="dies", deaths=deaths, tally=str(tally)),
        *(DyingSpec(run_id=f"ok{i}") for i in range(3, 6)),
    ]
    bar = _Quiet(0)
    out = tmp_path / "study"
    result = run_study(specs, out, execute=dying_execute, jobs=2, progress=lambda n: bar)
    states = {r.run_id: r.state for r in result.results}
    assert all(states[s.run_id] == "finished" for s in specs if not s.deaths), states
    assert any(line.startswith("a worker died flying") for line in bar.lines), bar.lines
    if deaths <= RETRIES:
        assert states["dies"] == "finished" and tally.read_text() == str(deaths + 1)
    else:
        dies = next(r for r in result.results if r.run_id == "dies")
        assert dies.state == "failed" and tally.read_text() == str(RETRIES + 1)
        assert dies.error == f"its worker died each time it was flown ({RETRIES + 1} attempts)"
        assert not (out / RUNS / "dies").exists()
    for d in (out / RUNS).iterdir():
        assert states[d.name] == "finished" and (d / "summary.json").is_file()


def test_the_stop_file_interrupts_a_run_flying_in_a_thread(tmp_path):
    """A Dask worker flies its runs in a thread, which no signal reaches."""
    (tmp_path / RUNS).mkdir()
    stop = tmp_path / STOP_FILE
    with cf.ThreadPoolExecutor(max_workers=1) as pool:
        spec = FakeSpec(run_id="long", behaviour="wait")
        future = pool.submit(_run_one, fake_execute, spec, str(tmp_path), str(stop))
        result, took = _stopped(future, tmp_path / RUNS / "long" / "history.csv", stop)
        stop.unlink()
        after = pool.submit(_run_one, fake_execute, FakeSpec(run_id="next"), str(tmp_path), "x")
        assert after.result(timeout=10).state == "finished"  # nothing pending in the thread
    assert result.state == "interrupted" and took < 2.0
    assert sorted(p.name for p in (tmp_path / RUNS).iterdir()) == ["next"]


class _Elsewhere(cf.ThreadPoolExecutor):
    """Workers on other machines: the study folder is not where they look for it."""

    def submit(self, fn, /, *args, **kwargs):
        execute, spec, _, _, *rest = args
        return super().submit(fn, execute, spec, "/nonexistent/study", "/nonexistent/stop", *rest)


def test_workers_that_do_not_see_the_study_folder_send_their_runs_back(tmp_path):
    specs = [FakeSpec(run_id="a"), FakeSpec(run_id="b"), FakeSpec(run_id="x", behaviour="fail")]
    bar = _Quiet(0)
    with _Elsewhere(max_workers=2) as pool:
        result = run_study(
            specs, tmp_path, execute=fake_execute, executor=pool, progress=lambda n: bar
        )
    assert [r.state for r in result.results] == ["finished", "finished", "failed"]
    assert result.results[2].error == "the model refused"
    assert any("do not see" in line and "send each run's files back" in line for line in bar.lines)
    assert sorted(p.name for p in (tmp_path / RUNS).iterdir()) == ["a", "b"]
    for r, spec in zip(result.results[:2], specs, strict=False):
        d = tmp_path / RUNS / spec.run_id
        assert sorted(p.name for p in d.iterdir()) == ["history.csv", "summary.json"]
        assert r.summary == read_finished(d, spec) and r.files is None
    assert not Path("/nonexistent").exists()


class _Stream(io.StringIO):
    def __init__(self, tty):
        super().__init__()
        self.tty = tty

    def isatty(self):
        return self.tty


def test_the_progress_shows_rate_and_remaining_time_on_a_terminal_and_in_a_log():
    for tty in (False, True):
        stream = _Stream(tty)
        bar = Progress(3, stream)
        bar.note("3 of 6 runs kept from before; flying 3")
        for i in range(3):
            bar.update(f"run{i} finished")
        bar.close()
        text = stream.getvalue()
        assert "3 of 6 runs kept from before; flying 3\n" in text
        assert "run2 finished" in text and re.search(r"3/3 \[\d\d:\d\d<00:00, +[\d.]+", text)
        assert ("\r" in text) == tty
        if not tty:
            lines = text.splitlines()
            assert len(lines) == 4 and re.match(r"1/3 \[00:00<", lines[1]), lines
