"""A dataset carries its objects' physics and digests, its hand's digest and the machine; a rebuilt
object is caught by ``graspsim verify``, by a resumed ``generate`` and by every worker.

The objects are real user meshes built by CoACD; the grasps come from the real worker function
(one trial each) in this process.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import signal
import subprocess
import sys
import time

import pytest
import trimesh

from graspsim import objects
from graspsim.cli import main
from graspsim.data import GenerateConfig, generate, make_tasks, read_manifest, run_task
from graspsim.data.dataset import DatasetDirError, DatasetStore
from graspsim.data.provenance import ProvenanceError, changes, folder_digest
from graspsim.data.summary import summarize


def _box(tmp_path, mass):
    path = tmp_path / "box.stl"
    trimesh.creation.box(extents=(0.05, 0.07, 0.09)).export(path)
    model, _ = objects.build_user_mesh(path, mass=mass, name="box", grids=False)
    return model


def _config() -> GenerateConfig:
    return GenerateConfig.from_dict({
        "dataset": {"name": "boxes", "objects": ["box"], "grasps_per_object": 2, "trials": 1,
                    "seed": 3},
        "sampler": {"max_attempts": 4},
    })


def _dataset(out, config):
    with DatasetStore.open(out, config, config_source="test") as store:
        for task in store.pending():
            store.add(run_task(task))
        store.finish(summarize(store.records.values(), config.dataset.objects))
    return read_manifest(out)


def test_a_rebuilt_object_is_caught_by_verify_and_by_a_resumed_generate(
        tmp_path, user_objects, capsys):
    _box(tmp_path, 0.3)
    config = _config()
    out = tmp_path / "ds"
    manifest = _dataset(out, config)
    box = manifest["provenance"]["objects"]["box"]
    assert box["mass"] == 0.3 and box["scale"] == 1.0 and box["material"] == "plastic"
    assert box["friction"] == 0.8 and box["riser"] is None and len(box["inertia"]) == 3
    assert {"object.json", "model.xml", "box.obj"} <= set(box["files"])
    assert manifest["provenance"]["hand"]["name"] == "barrett"
    assert "barrett.xml" in manifest["provenance"]["hand"]["files"]
    assert manifest["provenance"]["environment"]["packages"]["mujoco"]
    assert main(["verify", str(out)]) == 0
    assert capsys.readouterr().out.strip().endswith("sound")

    _box(tmp_path, 0.6)  # the same name, twice the mass
    assert main(["verify", str(out)]) == 1
    printed = capsys.readouterr().out
    assert "object 'box' differs" in printed and "mass 0.3 -> 0.6" in printed
    assert "CHANGED" in printed and "rebuild the changed object" in printed
    assert main(["verify", str(out), "--json"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert not report["ok"] and len(report["changed"]) == 1
    before = (out / "_manifest.json").read_bytes()
    with pytest.raises(DatasetDirError, match="object 'box' differs.*mass 0.3 -> 0.6.*another"):
        generate(config, out, workers=1, progress=False)
    assert (out / "_manifest.json").read_bytes() == before  # nothing written on refusal

    _box(tmp_path, 0.3)  # rebuilt as it was: the same digests, sound again
    assert main(["verify", str(out)]) == 0


def test_a_worker_with_other_object_files_refuses_its_task(tmp_path, user_objects):
    _box(tmp_path, 0.3)
    with DatasetStore.open(tmp_path / "ds", _config()) as store:
        task = store.pending()[0]
    assert task.expected is not None
    assert run_task(task)["grasp_id"] == task.grasp_id  # the job's files: it runs
    stale = dataclasses.replace(task, expected=("0" * 64, task.expected[1]))
    with pytest.raises(ProvenanceError, match="other object 'box' files than the job"):
        run_task(stale)
    other_hand = dataclasses.replace(task, expected=(task.expected[0], "0" * 64))
    with pytest.raises(ProvenanceError, match="hand 'barrett'"):
        run_task(other_hand)
    assert [t.expected for t in make_tasks(_config())] == [None, None]  # unchecked by default


def test_changes_name_the_moved_physics_and_files(tmp_path):
    (tmp_path / "model.xml").write_text("<mujoco/>")
    (tmp_path / "README.md").write_text("notes")
    first = folder_digest(tmp_path)
    assert list(first["files"]) == ["model.xml"]  # the README does not decide behaviour
    (tmp_path / "README.md").write_text("other notes")
    assert folder_digest(tmp_path) == first
    (tmp_path / "model.xml").write_text("<mujoco model='x'/>")
    second = folder_digest(tmp_path)
    recorded = {"objects": {"o": {"mass": 1.0, **first}}, "hand": {"name": "h", **first}}
    now = {"objects": {"o": {"mass": 2.0, **second}}, "hand": {"name": "h", **second}}
    assert changes(recorded, recorded) == []
    assert changes(recorded, now) == [
        "object 'o' differs from the one the dataset was made with (mass 1.0 -> 2.0; files "
        "model.xml)",
        "hand 'h' differs from the one the dataset was made with (files model.xml)"]


def test_a_dask_worker_with_another_build_of_the_object_refuses_the_job(tmp_path):
    """A real ``dask scheduler`` and ``dask worker``; the worker's user objects hold the box at
    0.6 kg, the job's at 0.3 kg: the job ends with exit 2 naming the object and the fix, and
    records no grasp of the worker's box."""
    mine, theirs = tmp_path / "mine", tmp_path / "theirs"
    for root, mass in ((mine, 0.3), (theirs, 0.6)):
        mesh = tmp_path / f"box{mass}.stl"
        trimesh.creation.box(extents=(0.05, 0.07, 0.09)).export(mesh)
        objects.build_user_mesh(mesh, mass=mass, name="box", grids=False, root=root)
    config = tmp_path / "boxes.toml"
    config.write_text('[dataset]\nname = "boxes"\nobjects = ["box"]\ngrasps_per_object = 2\n'
                      'trials = 1\nseed = 3\n[sampler]\nmax_attempts = 4\n')
    dask = os.path.join(os.path.dirname(sys.executable), "dask")
    sfile = tmp_path / "scheduler.json"
    log = open(tmp_path / "dask.log", "w")  # noqa: SIM115 - closed below
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--no-dashboard", "--scheduler-file", str(sfile)],
                              stdout=log, stderr=subprocess.STDOUT, start_new_session=True)]
    try:
        deadline = time.monotonic() + 60
        while not sfile.is_file() and time.monotonic() < deadline:
            time.sleep(0.2)
        address = json.loads(sfile.read_text())["address"]
        procs.append(subprocess.Popen(
            [dask, "worker", address, "--nworkers", "1", "--nthreads", "1", "--no-nanny",
             "--no-dashboard"], stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
            env={**os.environ, "GRASPSIM_OBJECTS_DIR": str(theirs)}))
        job = subprocess.run(
            [sys.executable, "-m", "graspsim", "generate", "--config", str(config), "--out",
             str(tmp_path / "ds"), "--scheduler", address, "--quiet"],
            capture_output=True, text=True, timeout=300,
            env={**os.environ, "GRASPSIM_OBJECTS_DIR": str(mine)})
    finally:
        for proc in procs:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
        log.close()
    assert job.returncode == 2, job.stderr[-2000:]  # a GraspsimError, as a WorkerDied is
    assert "other object 'box' files than the job" in job.stderr
    assert "rerun the same command to resume" in job.stderr
    assert not any(read_manifest(tmp_path / "ds")["counts"].values())
