"""The shared study runner: a study never keeps a broken run.

A fake study (``cli_helpers.fake_execute``) makes runs that finish, fail, crash, are
interrupted or break while writing; the real study's Ctrl-C, resume and lock are tested
through the installed command in ``test_study.py``.
"""

from __future__ import annotations

import concurrent.futures as cf
import io
import json
import re
import time

from cli_helpers import FakeSpec, fake_execute

from jsbsim_bridge.studies.runner import (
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


def test_the_stop_file_interrupts_a_running_worker_and_no_queued_run_starts(tmp_path):
    """What Ctrl-C does to the workers, also where the terminal's signal does not reach
    them: the running run stops at once and removes its files; queued runs never start."""
    specs = [FakeSpec(run_id="long", behaviour="wait"), FakeSpec(run_id="queued")]
    (tmp_path / RUNS).mkdir()
    stop = tmp_path / STOP_FILE
    with cf.ProcessPoolExecutor(max_workers=1, initializer=_ignore_sigint) as pool:
        futures = [pool.submit(_run_one, fake_execute, s, str(tmp_path), str(stop)) for s in specs]
        deadline = time.monotonic() + 30
        while not (tmp_path / RUNS / "long" / "history.csv").exists():
            assert time.monotonic() < deadline
            time.sleep(0.05)
        t0 = time.monotonic()
        stop.touch()
        first = futures[0].result(timeout=10)
        took = time.monotonic() - t0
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
