"""graspsim reproduce: settings, refused folders, thresholds the data cannot split, end to end."""

import csv
import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest

from graspsim.cli import main
from graspsim.errors import ConfigError
from graspsim.learn import ExperimentConfig, make_surrogate_grasps, usable_thresholds
from graspsim.report.reproduction import (
    QUICK_CONFIG,
    QUICK_GRASPS_PER_OBJECT,
    THESIS_CONFIG,
    ReproduceDirError,
    check_out_dir,
    load_settings,
)

FIGURES = ("figure_3_3_energy", "success_rates", "figure_4_1_contours", "figure_4_2_grasps",
           "figure_4_3_precision", "fidelity_base_rates", "fidelity_gallery", "trust",
           "active", "surrogate_maps")
TABLES = ("table_4_1", "table_a_1", "tpr_at_fpr", "table_4_1_vs_thesis", "table_a_1_vs_thesis")


def test_settings_thesis_and_quick():
    thesis = load_settings()
    assert thesis.config_path == THESIS_CONFIG and not thesis.quick
    assert thesis.generate.dataset.grasps_per_object * len(thesis.generate.dataset.objects) == 522
    assert thesis.experiment == ExperimentConfig()
    quick = load_settings(quick=True, workers=1)
    assert quick.config_path == QUICK_CONFIG
    assert quick.generate.dataset.grasps_per_object >= QUICK_GRASPS_PER_OBJECT
    assert quick.experiment.n_splits == 10 and quick.experiment.n_jobs == 1
    assert (quick.experiment.table_bin_size, quick.experiment.table_energy_threshold) == (30, 30)


def test_settings_read_an_evaluate_table_and_refuse_bad_keys(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text('[dataset]\nobjects = ["soda_can"]\ngrasps_per_object = 3\n'
                    '[evaluate]\nn_splits = 7\nbin_sizes = [20]\n')
    settings = load_settings(path)
    assert settings.generate.dataset.objects == ("soda_can",)
    assert settings.experiment.n_splits == 7 and settings.experiment.bin_sizes == (20,)
    path.write_text('[dataset]\nobjects = ["soda_can"]\n[evaluate]\nsplits = 7\n')
    with pytest.raises(ConfigError, match="splits"):
        load_settings(path)
    with pytest.raises(ConfigError, match="--workers"):
        load_settings(workers=0)


def test_out_dir_refuses_foreign_content(tmp_path):
    assert check_out_dir(tmp_path / "new") == tmp_path / "new"
    (tmp_path / "only_dataset" / "dataset").mkdir(parents=True)
    check_out_dir(tmp_path / "only_dataset")
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    with pytest.raises(ReproduceDirError, match="notes.txt"):
        check_out_dir(foreign)
    fake = tmp_path / "fake"
    fake.mkdir()
    (fake / "report.md").write_text("someone else's")
    with pytest.raises(ReproduceDirError, match="report.md"):
        check_out_dir(fake)  # our file names, but no reproduce.json of ours
    (tmp_path / "file").write_text("x")
    with pytest.raises(ReproduceDirError, match="is a file"):
        check_out_dir(tmp_path / "file")
    assert main(["reproduce", "--quick", "--quiet", "--out", str(foreign)]) == 2


def test_thresholds_that_leave_a_training_third_single_class_are_left_out():
    grasps = make_surrogate_grasps(30, 4, seed=0)
    low = float(np.sort(grasps.energy)[1]) + 1e-6  # two grasps below: some third has none
    config = ExperimentConfig(n_splits=20, energy_thresholds=(low, 30.0), bin_sizes=(10,))
    kept, dropped = usable_thresholds(grasps, config)
    assert kept == (30.0,)
    assert list(dropped) == [low] and "2 of 30 grasps" in dropped[low]


def _image_links(text):
    return re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)


@pytest.mark.slow
def test_reproduce_quick_end_to_end(tmp_path, capsys):
    out = tmp_path / "run"
    # As a user runs it (its own process, progress on stderr), every warning shown once per
    # place (PYTHONWARNINGS=default): the console must hold progress lines and no warning.
    run = subprocess.run([sys.executable, "-m", "graspsim", "reproduce", "--quick",
                          "--workers", "2", "--out", str(out), "--json"],
                         capture_output=True, text=True, timeout=900,
                         env={**os.environ, "PYTHONWARNINGS": "default"})
    assert run.returncode == 0, run.stderr[-3000:]
    assert "reproduce [7/7] report" in run.stderr
    lines = run.stderr.splitlines()
    python_warnings = [line for line in lines if re.search(r"[A-Za-z]*Warning\b|warnings\.warn",
                                                           line)]
    assert python_warnings == [], "\n".join(python_warnings)
    # graspsim's own notices: the 60 quick grasps cannot split two of the thesis' thresholds
    notices = [line for line in lines if "warning" in line.lower()]
    assert notices and all(re.search(r"warning: energy threshold \d+ left out", line)
                           for line in notices), notices
    printed = json.loads(run.stdout)
    assert [f["key"] for f in printed["findings"]] == [
        "filtering_raises_precision", "predicted_falls", "gp_equals_lr_above_local",
        "lr_faster_than_gp"]
    assert all(f["outcome"] in ("holds", "does not hold", "undetermined")
               for f in printed["findings"])

    for stem in FIGURES:
        for suffix in (".png", ".pdf"):
            path = out / "figures" / f"{stem}{suffix}"
            assert path.stat().st_size > 1000, path
    for name in TABLES:
        for suffix in (".md", ".csv", ".json"):
            assert (out / "tables" / f"{name}{suffix}").stat().st_size > 0
        with open(out / "tables" / f"{name}.csv", newline="") as fh:
            rows = list(csv.DictReader(fh))
        assert [r["precision_threshold"] for r in rows] == ["none", "0.5", "0.6", "0.7", "0.8",
                                                            "0.9"]
        data = json.loads((out / "tables" / f"{name}.json").read_text())
        assert len(data["rows"]) == 6 and data["settings"]["bin_size"] == 30
    for name in ("findings.json", "reproduce.json", "experiment/run.json"):
        json.loads((out / name).read_text())
    fidelity = json.loads((out / "fidelity.json").read_text())
    assert fidelity["validation"]["passed"] is True
    per_object = fidelity["summary"]["per_object"]
    assert set(per_object) == {"soda_can", "water_bottle", "pitcher"}
    assert sum(r["n"] for r in per_object.values()) == fidelity["summary"]["overall"]["n"]
    assert [t["target"][:9] for t in fidelity["summary"]["targets"]] == [
        "base rate", "every obj", "intermedi"]

    report = (out / "report.md").read_text()
    links = _image_links(report)
    assert sorted(links) == sorted(f"figures/{stem}.png" for stem in FIGURES)
    for link in links:
        assert (out / link).is_file()
    for stem in FIGURES:
        assert f"figures/{stem}.pdf" in report
    for f in printed["findings"]:
        assert f["outcome"] in report
    assert "0.8367" in report  # the thesis' numbers beside ours
    assert "## Fidelity of the ground truth" in report and "pinch_static" in report
    trust = json.loads((out / "trust.json").read_text())
    assert trust["delta"] == 0.1
    from graspsim.learn.surrogates import SURROGATES

    # quick.toml runs the nominal trial, so the simulated surrogate is compared too
    assert {(r["surrogate"], r["method"]) for r in trust["surrogates"]} == {
        (c, m) for c in SURROGATES for m in ("thesis", "guaranteed", "ltt")}
    assert all(r["target"] == 0.9 and r["classifier"] == "global_lr" for r in trust["surrogates"])
    assert "### Every surrogate compared" in report
    assert {(r["method"], r["target"]) for r in trust["results"]} == {
        (m, t) for m in ("none", "thesis", "thesis_abstain", "guaranteed", "ltt")
        for t in (0.8, 0.85, 0.9, 0.95)}
    for r in trust["results"]:
        assert r["n_splits"] + r["skipped_splits"] == 10 and 0.0 <= r["coverage"] <= 1.0
    assert "## Trust: promised against delivered precision" in report
    active = trust["active"]
    assert {r["strategy"] for r in active["records"]} == {"active", "random", "random_positive"}
    for r in active["records"]:
        assert 0 < r["spent"] <= r["budget"] and 0.0 <= r["coverage"] <= 1.0
    assert {q["denominator"] for q in active["ratios"]} == {"random", "random_positive"}
    assert "### Where to test next" in report

    # Again into the same folder: the dataset is reused, the outputs replaced.
    assert main(["reproduce", "--quick", "--quiet", "--workers", "2", "--out", str(out)]) == 0
    provenance = json.loads((out / "reproduce.json").read_text())
    assert provenance["generate"]["new"] == 0 and provenance["generate"]["complete"]
    # it names the objects and hand the labels belong to, as the dataset's manifest does
    made_from = provenance["provenance"]
    assert set(made_from["objects"]) == set(provenance["generate"]["config"]["dataset"]["objects"])
    assert all(len(o["digest"]) == 64 and o["mass"] > 0 for o in made_from["objects"].values())
    assert made_from["hand"]["name"] == "barrett" and len(made_from["hand"]["digest"]) == 64
    assert not [p for p in out.iterdir() if p.name.startswith(".reproduce-")]
