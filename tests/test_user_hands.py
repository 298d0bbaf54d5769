"""User hands (graspsim hand add): a Menagerie-style MJCF plus a spec, wrapped on graspsim's
wrist, registered, refused with the fix when wrong, and usable for shake, score, sampling and a
small dataset. Real MuJoCo; a two-finger hinge gripper of primitives (tests/data)."""

from __future__ import annotations

import json
from pathlib import Path

import mujoco
import numpy as np
import pytest
from dm_control import mjcf

from graspsim.assets.hands import USER_HAND_METRICS, UnknownHandError, get_hand, hand_names
from graspsim.assets.user_hands import UserHandError, add_hand
from graspsim.cli import main
from graspsim.data import GenerateConfig, check_table, read_dataset
from graspsim.data.generate import generate
from graspsim.schema import METRIC_NAMES
from graspsim.scoring import score
from graspsim.sim import Grasp, shake

DATA = Path(__file__).parent / "data" / "two_finger_hand"
NAME = "test_two_finger"  # unique: scenes and scorers are cached by hand name
SIDE = dict(position=(-0.043, 0.0, 0.061), quaternion=(0.70710678, 0.0, 0.70710678, 0.0))


def _spec(tmp: Path, **changes) -> Path:
    text = (DATA / "spec.toml").read_text().replace('name = "two_finger"', f'name = "{NAME}"')
    lines = [line for line in text.splitlines() if line.split(" = ")[0] not in changes]
    lines += [f"{key} = {json.dumps(value)}" for key, value in changes.items()
              if value is not None]
    path = tmp / "spec.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture(scope="module")
def hands_dir(tmp_path_factory):
    """A hands folder holding the test hand, added through the CLI."""
    root = tmp_path_factory.mktemp("hands")
    patch = pytest.MonkeyPatch()
    patch.setenv("GRASPSIM_HANDS_DIR", str(root))
    spec = _spec(tmp_path_factory.mktemp("spec"))
    assert main(["hand", "add", str(DATA / "two_finger.xml"), "--spec", str(spec)]) == 0
    yield root
    patch.undo()


def test_an_added_hand_is_listed_wrapped_on_the_wrist_and_loads_in_both_parsers(hands_dir,
                                                                                capsys):
    assert main(["hand", "list", "--json"]) == 0
    hands = json.loads(capsys.readouterr().out)["hands"]
    assert {"name": NAME, "fingers": 2, "source": f"user: {hands_dir / NAME}"} in hands
    assert hand_names()[:2] == ["barrett", "parallel_jaw"]
    spec = get_hand(NAME)
    assert spec.fingers == ("hand_left", "hand_right") and spec.metrics == USER_HAND_METRICS
    model = mujoco.MjModel.from_xml_path(str(spec.mjcf))
    for joint in ("wrist_x", "wrist_y", "wrist_z", "wrist_rx", "wrist_ry", "wrist_rz"):
        assert model.actuator(joint).trntype == mujoco.mjtTrn.mjTRN_JOINT
    assert np.all(model.body_gravcomp[1:] == 1.0)  # an arm carries the hand (0: the world)
    mjcf.from_path(str(spec.mjcf))  # the shake scene composes it with dm_control
    hand = spec.hand_class(model, prefix="")
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    # the palm frame is the spec's site: the palm body sits where grip_frame is
    np.testing.assert_allclose(data.site_xpos[model.site("hand_grip_frame").id],
                               data.xpos[hand.palm_id], atol=1e-12)
    # made virtual contacts: one per pad, normal toward the approach axis
    normals = hand.virtual_contacts(data).normals
    np.testing.assert_allclose(normals, [[0, -1, 0], [0, 1, 0]], atol=1e-9)


def _refused(tmp_path, match, xml=None, **changes):
    before = sorted(Path(tmp_path / "hands").glob("*")) if (tmp_path / "hands").exists() else []
    with pytest.raises(UserHandError, match=match):
        add_hand(xml or DATA / "two_finger.xml", _spec(tmp_path, **changes), tmp_path / "hands")
    after = sorted(Path(tmp_path / "hands").glob("*")) if (tmp_path / "hands").exists() else []
    assert after == before  # nothing half-written


def test_a_bad_hand_or_spec_is_refused_with_the_fix_and_nothing_written(tmp_path):
    _refused(tmp_path, r"unknown keys \['fingers_open'\]", fingers_open=[0])
    _refused(tmp_path, "no body or site 'wrist_cam' \\(spec key palm\\)", palm="wrist_cam")
    _refused(tmp_path, r"no actuator \['squeeze'\] \(spec key actuators\)",
             actuators=["squeeze"])
    _refused(tmp_path, r"no geom \['thumb_pad'\]", pads=["left_pad", "thumb_pad"])
    _refused(tmp_path, "pads lie on one body", pads=["left_pad", "left_link"])
    _refused(tmp_path, "two distinct contact geoms", pads=["left_pad", "left_pad"])
    _refused(tmp_path, "name must be a string", name=5)
    _refused(tmp_path, "open must give one number per actuator", open=[True])
    _refused(tmp_path, "open must give one number per actuator", open=[0.0, 0.0])
    _refused(tmp_path, "is a built-in hand's", name="parallel_jaw")
    _refused(tmp_path, "use lower-case letters", name="Two Finger")
    free = tmp_path / "free.xml"
    free.write_text((DATA / "two_finger.xml").read_text().replace(
        '<body name="base">', '<body name="base"><freejoint/>'))
    _refused(tmp_path, "has a free joint", xml=free)
    broken = tmp_path / "broken.xml"
    broken.write_text("<mujoco><worldbody><body></mujoco>")
    _refused(tmp_path, "does not compile as MJCF", xml=broken)
    with pytest.raises(UnknownHandError, match="graspsim hand add FILE.xml --spec SPEC.toml"):
        get_hand("not_added")


def test_an_added_hand_cannot_be_added_twice(hands_dir):
    with pytest.raises(UserHandError, match="exists already"):
        add_hand(DATA / "two_finger.xml", _spec(hands_dir.parent), hands_dir)
    assert (hands_dir / NAME / "hand.xml").is_file()


def test_a_user_hand_shakes_scores_and_labels_a_small_dataset(hands_dir, tmp_path):
    grasp = Grasp("soda_can", spread=0.0, preshape=(0.0, 0.0), hand=NAME, **SIDE)
    result = shake(grasp, trials=3, seed=0)
    assert result.success_rate == 1.0 and result.closed.joints is not None
    assert {"hand_left", "hand_right"} <= set(result.closed.contact_links)
    scored = score(result.closed)
    for name in METRIC_NAMES:
        assert np.isfinite(scored.metrics[name]) == (name in USER_HAND_METRICS), name
    assert all(np.isfinite(v) for v in scored.energies.values()) and scored.gws_epsilon > 0
    config = GenerateConfig.from_dict({"dataset": {
        "name": "user", "objects": ["soda_can"], "grasps_per_object": 2, "trials": 2,
        "seed": 0, "hand": NAME}})
    generate(config, tmp_path / "user", workers=1)
    table = read_dataset(tmp_path / "user")
    assert table.num_rows == 2 and check_table(table, hand=NAME) == []
    assert all(r["status"] == "ok" for r in table.to_pylist())


def test_only_the_files_the_mjcf_refers_to_are_copied_with_the_hand(tmp_path):
    """A mesh hand in a Menagerie-style folder (meshdir assets/): its mesh travels with it, an
    unrelated file of that folder does not, and the wrapped hand loads from its own folder."""
    import trimesh

    source = tmp_path / "source_hand"
    (source / "assets").mkdir(parents=True)
    trimesh.creation.box((0.06, 0.12, 0.04)).export(source / "assets" / "base.stl")
    (source / "notes.txt").write_text("not part of the model")
    xml = (DATA / "two_finger.xml").read_text().replace(
        '<compiler angle="radian" autolimits="true"/>',
        '<compiler angle="radian" autolimits="true" meshdir="assets"/>'
        '<asset><mesh name="base" file="base.stl"/></asset>').replace(
        '<geom name="base_box" type="box" size="0.03 0.06 0.02"',
        '<geom name="base_box" type="mesh" mesh="base"')
    (source / "hand.xml").write_text(xml)
    folder = add_hand(source / "hand.xml", _spec(tmp_path, name="mesh_two_finger"),
                      tmp_path / "hands")
    files = sorted(str(f.relative_to(folder)) for f in folder.rglob("*") if f.is_file())
    assert files == ["hand.xml", "source/assets/base.stl", "spec.toml"]
    mujoco.MjModel.from_xml_path(str(folder / "hand.xml"))
    mjcf.from_path(str(folder / "hand.xml"))
