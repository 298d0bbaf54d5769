"""``graspsim generate`` and ``graspsim export`` end to end on experiments/quick.toml.

One uninterrupted run with two local workers is the reference; a run killed with SIGKILL and
rerun, and a run on a real Dask scheduler with worker processes (one of them killed with
SIGKILL mid-run), must give the same rows. Only the timing columns (wall
seconds, ``TIMING_COLUMNS``) are left out of the comparisons.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

import pyarrow as pa
import pyarrow.compute as pc
import pytest

from graspsim.cli import main
from graspsim.data import TIMING_COLUMNS, check_table, read_dataset, read_manifest
from graspsim.data.dataset import JOURNAL, JOURNAL_DIR
from graspsim.data.progress import Progress
from graspsim.learn.dataset import read_grasps
from graspsim.paths import EXPERIMENTS_DIR
from graspsim.schema import ENERGY_COLUMNS, METRIC_NAMES, TRUTH_COLUMN

QUICK = EXPERIMENTS_DIR / "quick.toml"
pytestmark = pytest.mark.slow


def _run(*argv: str) -> tuple[int, str]:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main([str(a) for a in argv])
    return code, out.getvalue()


def _rows(path) -> pa.Table:
    return read_dataset(path, rejected=True).drop_columns(list(TIMING_COLUMNS))


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("generate") / "quick"
    code, text = _run("generate", "--config", QUICK, "--out", out, "--workers", 2, "--quiet",
                      "--json")
    assert code == 0, text
    return out, json.loads(text)


def test_quick_end_to_end_with_two_workers(reference):
    out, summary = reference
    assert summary["complete"] and summary["total"]["grasps"] == 6 and summary["new"] == 6
    assert {name: p["grasps"] for name, p in summary["objects"].items()} == {
        "soda_can": 2, "water_bottle": 2, "pitcher": 2}
    table = read_dataset(out, rejected=True)
    assert table.num_rows == 6 and check_table(table) == []
    assert table.column("grasp_id").to_pylist()[:2] == ["soda_can-0000", "soda_can-0001"]
    for field in table.schema:
        assert re.fullmatch(r"[a-z][a-z0-9_]*", field.name)
        assert b"unit" in field.metadata
    assert {*METRIC_NAMES, *ENERGY_COLUMNS, TRUTH_COLUMN} <= set(table.column_names)
    labelled = read_dataset(out)
    assert set(labelled.column("status").to_pylist()) <= {"ok"}
    assert read_grasps(out).n_rows == labelled.num_rows  # what graspsim evaluate reads
    manifest = read_manifest(out)
    assert manifest["complete"] and manifest["graspsim_version"]
    assert manifest["config"]["dataset"]["trials"] == 3
    assert all(len(s) == 3 for s in table.column("trial_status").to_pylist()
               if s is not None)
    # quick.toml runs the unperturbed trial apart: a surrogate column, not a fourth trial
    wrong = labelled.set_column(labelled.schema.get_field_index("nominal_held"), "nominal_held",
                                pa.array([0.5] * labelled.num_rows, pa.float64()))
    assert any("does not match nominal_status" in p for p in check_table(wrong))
    for row in labelled.to_pylist():
        assert row["nominal_status"] in ("success", "failure", "unstable", "invalid")
        assert row["nominal_held"] == float(row["nominal_status"] == "success")
        assert row["n_trials"] == 3


def test_a_job_killed_part_way_resumes_to_the_same_rows(reference, tmp_path, capsys):
    out = tmp_path / "killed"
    journal = out / JOURNAL_DIR / JOURNAL
    proc = subprocess.Popen(
        [sys.executable, "-m", "graspsim", "generate", "--config", str(QUICK), "--out",
         str(out), "--workers", "1", "--quiet"],
        start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 300
        while not (journal.exists() and journal.read_bytes().count(b"\n") >= 1):
            assert proc.poll() is None, proc.stderr.read().decode()
            assert time.monotonic() < deadline, "no grasp finished"
            time.sleep(0.05)
        os.kill(proc.pid, signal.SIGKILL)  # the job only: its workers must notice and exit
        proc.wait()
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.stderr.close()
    done = journal.read_bytes().count(b"\n")
    assert 1 <= done < 6
    with open(journal, "ab") as fh:  # and a line torn by the kill
        fh.write(b'{"grasp_id": "pitcher-0001", "obj')
    code, text = _run("generate", "--config", QUICK, "--out", out, "--workers", 2, "--json")
    assert code == 0
    summary = json.loads(text)
    assert summary["resumed"] == done and summary["new"] == 6 - done
    err = capsys.readouterr().err  # the progress, in plain lines (stderr is no terminal)
    assert f"generate: {6 - done} grasps to do, {done} done before, on a " in err
    assert f"generate: {done}/6 ({100 * done / 6:.0f}%) ? grasps/s  left ?\n" in err
    assert "generate: 6/6 (100%) " in err and "\r" not in err
    resumed, whole = _rows(out), _rows(reference[0])
    assert resumed.column("grasp_id").to_pylist() == whole.column("grasp_id").to_pylist()
    assert resumed.equals(whole)
    assert journal.read_bytes().count(b"\n") == 6  # no duplicates
    # and rerunning a finished job changes nothing
    assert _run("generate", "--config", QUICK, "--out", out, "--quiet")[0] == 0
    assert _rows(out).equals(whole)
    assert capsys.readouterr().err == ""  # --quiet: no progress


def test_ctrl_c_saves_the_grasps_done_and_exits_130(reference, tmp_path):
    out = tmp_path / "interrupted"
    journal = out / JOURNAL_DIR / JOURNAL
    proc = subprocess.Popen(
        [sys.executable, "-m", "graspsim", "generate", "--config", str(QUICK), "--out",
         str(out), "--workers", "2"],
        start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 300
        while not (journal.exists() and journal.read_bytes().count(b"\n") >= 1):
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C in a terminal sends
        _, err = proc.communicate(timeout=120)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130 and b"run the same command again" in err
    assert b"generate: 0/6 (0%) ? grasps/s  left ?\n" in err and b"\r" not in err
    done = {json.loads(line)["grasp_id"] for line in journal.read_bytes().splitlines()}
    saved = set(read_dataset(out, rejected=True).column("grasp_id").to_pylist())
    assert done and done <= saved
    whole = _rows(reference[0])
    saved_rows = whole.filter(pc.is_in(whole.column("grasp_id"), pa.array(sorted(saved))))
    assert _rows(out).equals(saved_rows)


def _dask(*args, log):
    """Start a ``dask`` command line (scheduler or worker) as its own process group."""
    return subprocess.Popen([os.path.join(os.path.dirname(sys.executable), "dask"), *args],
                            stdout=log, stderr=subprocess.STDOUT, start_new_session=True)


def _stop(*procs):
    for proc in procs:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)


def test_a_real_dask_cluster_survives_a_killed_worker_and_gives_the_same_rows(reference,
                                                                               tmp_path):
    """A ``dask scheduler`` and two ``dask worker`` processes, started as a user would; one
    worker is killed with SIGKILL while the job runs: the scheduler hands its grasps to the
    other and the dataset's rows equal the local pool's."""
    config = tmp_path / "quick4.toml"
    config.write_text(QUICK.read_text().replace("grasps_per_object = 2",
                                                "grasps_per_object = 4"))
    assert "grasps_per_object = 4" in config.read_text()
    sfile = tmp_path / "scheduler.json"
    log = open(tmp_path / "dask.log", "w")  # noqa: SIM115 - closed below
    scheduler = _dask("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                      "--scheduler-file", str(sfile), log=log)
    workers = []
    try:
        deadline = time.monotonic() + 60
        while not sfile.is_file() and time.monotonic() < deadline:
            time.sleep(0.2)
        address = json.loads(sfile.read_text())["address"]
        workers = [_dask("worker", address, "--nworkers", "1", "--nthreads", "1",
                         "--no-nanny", "--no-dashboard", log=log) for _ in range(2)]
        out = tmp_path / "dask"
        job = subprocess.Popen([sys.executable, "-m", "graspsim", "generate", "--config",
                                str(config), "--out", str(out), "--scheduler", address,
                                "--quiet", "--json"], stdout=subprocess.PIPE, text=True)
        journal = out / JOURNAL_DIR / JOURNAL
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and job.poll() is None:
            if journal.is_file() and journal.read_bytes().count(b"\n") >= 2:
                break
            time.sleep(0.1)
        assert job.poll() is None, "the job ended before a worker could be killed"
        os.killpg(workers[0].pid, signal.SIGKILL)  # mid-run, grasps in flight on it
        text, _ = job.communicate(timeout=600)
    finally:
        _stop(*workers, scheduler)
        log.close()
    assert job.returncode == 0, (tmp_path / "dask.log").read_text()[-3000:]
    result = json.loads(text)
    assert "Dask cluster" in result["executor"] and result["complete"]
    rows = _rows(out)
    assert rows.num_rows == 12
    first_two = rows.filter(pc.less(rows.column("index"), 2))  # the reference's grasps
    assert first_two.equals(_rows(reference[0]))


def test_a_mismatched_output_folder_is_refused_unless_overwrite(reference, tmp_path, capsys):
    other = tmp_path / "other.toml"
    other.write_text('[dataset]\nobjects = ["soda_can"]\ngrasps_per_object = 1\ntrials = 1\n')
    out = tmp_path / "copy"
    shutil.copytree(reference[0], out)
    before = read_manifest(out)["config_hash"]
    code, _ = _run("generate", "--config", other, "--out", out, "--quiet")
    assert code == 2
    assert "another config" in capsys.readouterr().err
    assert read_manifest(out)["config_hash"] == before
    code, text = _run("generate", "--config", other, "--out", out, "--workers", 1,
                      "--overwrite", "--quiet", "--json")
    assert code == 0 and json.loads(text)["total"]["grasps"] == 1
    assert read_dataset(out, rejected=True).num_rows == 1
    assert sorted(p.name for p in out.glob("part-*.parquet")) in (
        [], ["part-000-soda_can.parquet"])


@pytest.mark.parametrize("argv, words", [
    (["--workers", "0"], ["--workers"]),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], ["--scheduler"]),
])
def test_bad_arguments_are_refused(argv, words, tmp_path, capsys):
    code, _ = _run("generate", "--config", QUICK, "--out", tmp_path / "x", *argv)
    assert code == 2
    err = capsys.readouterr().err
    assert all(w in err for w in words)


def test_a_bad_config_is_refused_by_key(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[dataset]\nobjects = ["soda_can"]\ntrials = 0\n')
    code, _ = _run("generate", "--config", bad, "--out", tmp_path / "x")
    assert code == 2 and "[dataset] trials" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_export_writes_one_flat_row_per_grasp(reference, tmp_path):
    out, _ = reference
    path = tmp_path / "grasps.csv"
    code, text = _run("export", out, "--csv", path)
    assert code == 0
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == read_dataset(out).num_rows
    header = rows[0].keys()
    assert {"trial_status_0", "trial_status_2", "contact_distances_mm_18"} <= set(header)
    assert "trial_status" not in header and "grasp_id" in header
    assert all(";" not in r["contact_links"] or r["contact_links"].startswith(("f", "palm"))
               for r in rows)
    code, _ = _run("export", out, "--csv", path, "--all")
    with open(path, newline="") as fh:
        assert len(list(csv.DictReader(fh))) == 6


class _Clock:
    """tqdm's clock, moved by hand: ``now`` seconds."""

    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


class _Terminal(io.StringIO):
    def isatty(self):
        return True


@pytest.fixture
def clock(monkeypatch):
    import tqdm.std

    fake = _Clock()
    monkeypatch.setattr(tqdm.std, "time", fake)
    return fake


def _shown(stream, statuses, clock, seconds):
    """A resumed job (4 of 10 done before) finishing ``statuses``, one every ``seconds``."""
    bar = Progress(10, 4, stream=stream, log_every=5.0)
    bar.note("generate: 6 grasps to do, 4 done before, on a local pool")
    bar.start()
    for status in statuses:
        clock.now += seconds
        bar.update({"status": status})
    bar.close()
    bar.close()  # a second close prints nothing
    return stream.getvalue()


def test_progress_in_a_log_is_plain_lines_every_log_every_seconds(clock):
    text = _shown(io.StringIO(), ["ok", "unlabelled", "ok", "error", "ok", "ok"], clock, 2.0)
    assert "\r" not in text and "\x1b" not in text
    lines = text.splitlines()
    assert lines[0] == "generate: 6 grasps to do, 4 done before, on a local pool"
    assert lines[1] == "generate: 4/10 (40%) ? grasps/s  left ?"
    # a line once 5 s have passed since the last: after 3 grasps (6 s), after 6 (12 s); the
    # rate is this run's, 0.5 grasps/s (the 4 resumed grasps left out)
    assert lines[2:] == ["generate: 7/10 (70%)  0.50 grasps/s  left 00:06, unlabelled 1",
                         "generate: 10/10 (100%)  0.50 grasps/s  left 00:00, unlabelled 1, "
                         "error 1"]


def test_progress_in_a_log_ends_with_the_last_counts(clock):
    text = _shown(io.StringIO(), ["ok", "ok"], clock, 1.0)  # no line was due: close draws
    assert text.splitlines()[-1] == "generate: 6/10 (60%)  1.00 grasps/s  left 00:04"


def test_progress_on_a_terminal_is_one_redrawn_bar(clock):
    text = _shown(_Terminal(), ["ok", "unlabelled", "ok"], clock, 0.5)
    assert text.startswith("generate: 6 grasps to do, 4 done before, on a local pool\n\r")
    assert text.endswith("7/10  2.00 grasps/s  left 00:01, unlabelled 1\n")
    assert text.count("\n") == 2  # the note, and the end of the bar's line
    assert "generate:  70%|" in text


def test_quiet_progress_prints_nothing(clock):
    stream = io.StringIO()
    bar = Progress(3, stream=stream, enabled=False)
    bar.note("a warning")
    bar.start()
    bar.update({"status": "ok"})
    bar.close()
    assert stream.getvalue() == ""
