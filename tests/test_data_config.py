"""The generation config: the shipped files load, and bad keys and values are refused by name."""

from __future__ import annotations

import hashlib

import pytest

from graspsim.data import GenerateConfig, load_config, make_tasks, object_key
from graspsim.errors import ConfigError
from graspsim.paths import EXPERIMENTS_DIR as EXPERIMENTS


def _config(**tables):
    document = {"dataset": {"objects": ["soda_can"], "grasps_per_object": 2, "trials": 3}}
    for name, table in tables.items():
        document[name] = {**document.get(name, {}), **table}
    return GenerateConfig.from_dict(document)


def test_the_shipped_configs_load():
    thesis = load_config(EXPERIMENTS / "thesis.toml")
    assert thesis.n_tasks == 522 and thesis.dataset.trials == 10
    assert len(thesis.dataset.objects) == 9 and thesis.dataset.grasps_per_object == 58
    quick = load_config(EXPERIMENTS / "quick.toml")
    assert len(quick.dataset.objects) == 3 and quick.dataset.trials == 3
    assert quick.n_tasks <= 9


def test_the_hash_depends_on_settings_not_on_spelling():
    a = _config(shake={"scene": {"impratio": 100}})  # an integer where a float is expected
    b = _config()
    assert a.hash == b.hash
    assert _config(dataset={"seed": 1}).hash != b.hash
    assert GenerateConfig.from_dict(b.to_dict()).hash == b.hash


@pytest.mark.parametrize("tables, words", [
    ({"dataset": {"grasps": 3}}, ["[dataset]", "grasps"]),
    ({"sampler": {"max_atempts": 3}}, ["[sampler]", "max_atempts"]),
    ({"shake": {"trials": 3}}, ["[shake]", "trials"]),
    ({"shake": {"scene": {"timstep": 0.01}}}, ["[shake.scene]", "timstep"]),
    ({"executor": {"workers": 2}}, ["executor"]),
    ({"dataset": {"grasps_per_object": 0}}, ["grasps_per_object", "minimum 1"]),
    ({"dataset": {"trials": 0}}, ["trials", "minimum 1"]),
    ({"dataset": {"trials": 2.5}}, ["trials", "whole number"]),
    ({"dataset": {"seed": -1}}, ["seed"]),
    ({"dataset": {"objects": "soda_can"}}, ["objects", "list"]),
    ({"dataset": {"objects": ["soda_can", "teapot"]}}, ["objects", "teapot", "pitcher"]),
    ({"dataset": {"objects": ["soda_can", "soda_can"]}}, ["objects", "repeat"]),
    ({"sampler": {"max_elevation": "high"}}, ["[sampler] max_elevation", "number"]),
    ({"sampler": {"max_elevation": 120.0}}, ["elevation"]),
    ({"shake": {"lift_height": "tall"}}, ["[shake] lift_height", "number"]),
    ({"shake": {"shake_cycles": 1.5}}, ["[shake] shake_cycles", "whole number"]),
    ({"shake": {"scene": {"integrator": 3}}}, ["[shake.scene] integrator", "string"]),
    ({"shake": {"scene": 3}}, ["scene", "table"]),
    ({"shake": {"scene": {"timestep": 0.0}}}, ["[shake.scene] timestep", "(0, 0.1]"]),
    ({"shake": {"scene": {"impratio": 0.5}}}, ["[shake.scene] impratio", ">= 1"]),
    ({"shake": {"scene": {"cone": "round"}}}, ["[shake.scene]", "cone", "elliptic"]),
    ({"sampler": {"strategy": "random"}}, ["strategy", "plausible", "broad"]),
    ({"sampler": {"require_antipodal": "no"}}, ["[sampler] require_antipodal", "true or false"]),
    ({"sampler": {"max_palm_gap": -0.01}}, ["[sampler] max_palm_gap", ">= 0"]),
])
def test_bad_configs_are_refused_with_the_key(tables, words):
    with pytest.raises(ConfigError) as info:
        _config(**tables)
    for word in words:
        assert word in str(info.value)


def test_a_config_without_objects_or_with_bad_toml_is_refused(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("[dataset]\ntrials = 3\n")
    with pytest.raises(ConfigError, match="objects"):
        load_config(path)
    path.write_text("[dataset\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(path)
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(tmp_path / "missing.toml")


def test_tasks_and_seeds_depend_on_the_object_name_not_its_place():
    ab = GenerateConfig.from_dict({"dataset": {"objects": ["soda_can", "pitcher"],
                                               "grasps_per_object": 3}})
    ba = GenerateConfig.from_dict({"dataset": {"objects": ["pitcher", "soda_can"],
                                               "grasps_per_object": 3}})
    tasks = make_tasks(ab)
    assert [t.grasp_id for t in tasks[:3]] == ["soda_can-0000", "soda_can-0001", "soda_can-0002"]
    seeds = {t.grasp_id: (t.sample_entropy, t.trial_seed) for t in tasks}
    assert seeds == {t.grasp_id: (t.sample_entropy, t.trial_seed) for t in make_tasks(ba)}
    assert len({s[1] for s in seeds.values()}) == len(seeds)
    # the key is a fixed function of the name: sha256("soda_can")[:4], big-endian
    assert object_key("soda_can") == int.from_bytes(
        hashlib.sha256(b"soda_can").digest()[:4], "big")


def test_constructors_store_and_the_registries_are_checked_by_the_readers(tmp_path):
    from graspsim.data import DatasetSettings, generate

    # the dataclass holds what it is given (no disk, no registry); its value checks stay
    settings = DatasetSettings(name="x", objects=("no_such_object",), hand="no_such_hand")
    assert settings.objects == ("no_such_object",)
    with pytest.raises(ConfigError, match="names repeat"):
        DatasetSettings(name="x", objects=("soda_can", "soda_can"))
    # the readers check the names against the object library and the hands, with the fix
    with pytest.raises(ConfigError, match=r"unknown object\(s\) \['no_such_object'\]"):
        GenerateConfig.from_dict({"dataset": {"name": "x", "objects": ["no_such_object"]}})
    with pytest.raises(ConfigError, match="\\[dataset\\] hand: unknown hand 'no_such_hand'"):
        GenerateConfig(settings.__class__(name="x", objects=("soda_can",),
                                          hand="no_such_hand")).check_known()
    # and so does generate, for a config built in code, before anything is written
    with pytest.raises(ConfigError, match="unknown object"):
        generate(GenerateConfig(settings), tmp_path / "out", workers=1)
    assert not (tmp_path / "out").exists()
