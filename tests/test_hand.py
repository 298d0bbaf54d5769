"""The Barrett model's structure: compiling, stepping, kinematics, virtual contacts, wrist commands.

Reference kinematics are GraspIt!'s Barrett DH chain (models/robots/Barrett/Barrett.xml),
written out here by hand, independent of barrett.xml.
"""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

from graspsim.assets import barrett, hand_measure
from graspsim.assets.hand import (
    ACTUATORS,
    BARRETT_XML,
    SCENE_XML,
    BarrettHand,
    WristSingularityError,
)
from graspsim.assets.hand_measure import warnings_raised
from graspsim.assets.kinematics import VIRTUAL_CONTACT_SITES, HandKinematics
from graspsim.cli import main
from graspsim.rotations import euler_xyz_to_mat, mat_to_euler_xyz, pose_matrix


def _rz(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def _rx(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _ry(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1.0]])


def _tr(x, y, z):
    t = np.eye(4)
    t[:3, 3] = (x, y, z)
    return t


def _dh(theta, a, alpha):
    return _rz(theta) @ _tr(a, 0, 0) @ _rx(alpha)


def graspit_fingertips(spread, proximal, distal):
    """GraspIt!'s Barrett DH chain (mm) -> fingertips (3, 3) in metres, palm frame."""
    deg = np.deg2rad
    bases = [_tr(25, 0, -1) @ _ry(np.pi), _tr(-25, 0, -1),
             _tr(0, -50, -1) @ _ry(-np.pi / 2) @ _rz(-np.pi / 2)]
    tips = []
    for i, base in enumerate(bases):
        t = base
        if i < 2:
            t = t @ _dh(spread + np.pi / 2, 50, (-np.pi / 2, np.pi / 2)[i])
        t = t @ _dh(proximal[i] + deg(5), 70, 0) @ _dh(distal[i] + deg(40), 55, 0)
        tips.append(t[:3, 3] / 1000.0)
    return np.array(tips)


@pytest.fixture(scope="module")
def hand():
    return BarrettHand.load()


def random_pose(rng):
    quat = rng.normal(size=4)
    return pose_matrix(rng.uniform(-0.5, 0.5, 3), quat / np.linalg.norm(quat))


@pytest.mark.parametrize("path", [BARRETT_XML, SCENE_XML], ids=["barrett", "scene"])
def test_steps_one_second_under_random_controls_without_warnings(path):
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    hand = BarrettHand(model)
    rng = np.random.default_rng(0)
    low, high = model.actuator_ctrlrange.T.copy()
    wrist = hand.wrist_ctrl_ids
    low[wrist], high[wrist] = [-0.05] * 3 + [-0.3] * 3, [0.05] * 3 + [0.3] * 3
    for step in range(int(1.0 / model.opt.timestep)):
        if step % 25 == 0:
            data.ctrl[:] = rng.uniform(low, high)
        mujoco.mj_step(model, data)
    assert warnings_raised(data) == {}
    assert np.all(np.isfinite(data.qpos))
    assert np.all(np.abs(data.qvel) < 100.0)


def test_named_dofs_and_actuators(hand):
    dofs = {d["name"]: d for d in hand.dofs()}
    assert dofs["spread"]["range"] == pytest.approx([0.0, np.pi])
    for f in ("f1", "f2", "f3"):
        assert dofs[f"{f}_proximal"]["range"] == pytest.approx([0.0, 2.44])
        assert dofs[f"{f}_distal"]["range"] == pytest.approx([0.0, 0.84])
    assert [a["name"] for a in hand.actuators()] == list(ACTUATORS)
    assert hand.model.nu == len(ACTUATORS)
    # the MuJoCo-free copy the metrics use (graspsim.assets.barrett) is the model's
    assert dofs["spread"]["range"] == pytest.approx(barrett.SPREAD_LIMIT, abs=1e-6)
    for f in barrett.FINGERS:
        assert dofs[f"{f}_proximal"]["range"] == pytest.approx(barrett.PROXIMAL_LIMIT, abs=1e-6)
        assert dofs[f"{f}_distal"]["range"] == pytest.approx(barrett.DISTAL_LIMIT, abs=1e-6)
    assert sum(hand.model.body_mass) == pytest.approx(0.609 + 2 * 0.141 + 3 * 0.062 + 3 * 0.042)


@pytest.mark.parametrize("spread", [0.0, np.pi / 3, np.pi])
def test_fingertips_match_graspit_kinematics_open_and_closed(hand, spread):
    data = mujoco.MjData(hand.model)
    for prox, dist in [(np.zeros(3), np.zeros(3)), (np.full(3, 2.44), np.full(3, 0.84))]:
        hand.set_configuration(data, pose=np.eye(4), spread=spread, proximal=prox, distal=dist)
        np.testing.assert_allclose(hand.fingertips(data), graspit_fingertips(spread, prox, dist),
                                   atol=0.003)


def test_fingertips_after_free_closing_match_graspit_closed_pose():
    run = hand_measure.free_closing(duration=1.6)
    closed = graspit_fingertips(0.0, np.full(3, 2.44), np.full(3, 0.84))
    np.testing.assert_allclose(run["fingertips"], closed, atol=0.003)


def test_numpy_kinematics_agrees_with_mujoco(hand):
    model = mujoco.MjModel.from_xml_path(str(BARRETT_XML))
    hand = BarrettHand(model)
    kin = HandKinematics.default()
    rng = np.random.default_rng(1)
    data = mujoco.MjData(model)
    poses, spreads, prox, dist, positions, normals, tips, geoms = [], [], [], [], [], [], [], []
    for _ in range(8):
        hand.set_mount(random_pose(rng))
        pose = hand.mount() @ pose_matrix(rng.uniform(-0.1, 0.1, 3),
                                          mujoco_quat(rng.uniform(-0.5, 0.5, 3)))
        s, p, q = rng.uniform(0, np.pi), rng.uniform(0, 2.44, 3), rng.uniform(0, 0.84, 3)
        hand.set_configuration(data, pose=pose, spread=s, proximal=p, distal=q)
        np.testing.assert_allclose(hand.configuration(data).pose, pose, atol=1e-9)
        vc = hand.virtual_contacts(data)
        poses.append(pose), spreads.append(s), prox.append(p), dist.append(q)
        positions.append(vc.positions), normals.append(vc.normals)
        tips.append(hand.fingertips(data))
        geoms.append([np.r_[g.pos, g.mat.ravel()] for g in hand.link_geoms(data)])
    vc = kin.virtual_contacts(np.array(poses), np.array(spreads), np.array(prox), np.array(dist))
    np.testing.assert_allclose(vc.positions, positions, atol=1e-9)
    np.testing.assert_allclose(vc.normals, normals, atol=1e-9)
    np.testing.assert_allclose(kin.fingertips(poses, spreads, prox, dist), tips, atol=1e-9)
    frames = kin.link_geom_frames(poses, spreads, prox, dist)
    ours = np.concatenate([frames[..., :3, 3], frames[..., :3, :3].reshape(8, -1, 9)], axis=-1)
    np.testing.assert_allclose(ours, geoms, atol=1e-9)


def mujoco_quat(euler):
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, euler_xyz_to_mat(euler).ravel())
    return quat


def test_virtual_contacts_are_graspits_nineteen(hand):
    data = mujoco.MjData(hand.model)
    hand.set_configuration(data, pose=np.eye(4), spread=0.0, proximal=np.zeros(3),
                           distal=np.zeros(3))
    vc = hand.virtual_contacts(data)
    assert vc.positions.shape == (19, 3) and vc.normals.shape == (19, 3) and vc.mu.shape == (19,)
    np.testing.assert_allclose(np.linalg.norm(vc.normals, axis=1), 1.0, atol=1e-9)
    tips = [i for i, n in enumerate(VIRTUAL_CONTACT_SITES) if n.endswith("_tip")]
    assert len(tips) == 3 and np.all(vc.mu[tips] == 1.0)
    assert np.all(np.delete(vc.mu, tips) == 0.2)
    palm = [i for i, n in enumerate(VIRTUAL_CONTACT_SITES) if n.startswith("vc_palm")]
    np.testing.assert_allclose(vc.normals[palm], [[0, 0, 1]] * 4, atol=1e-9)
    np.testing.assert_allclose(np.abs(vc.positions[palm, :2]), [[0.02, 0.0104], [0.02, 0.0096]] * 2,
                               atol=2e-4)
    # Fingertip normals tilt from the distal pad normal toward the tip: 45 deg on F1 and F2,
    # 51.4 deg on F3, as in GraspIt!'s all_16_contacts file.
    for f, i, expected in zip(("f1", "f2", "f3"), tips, (45.0, 45.0, 51.4), strict=True):
        pad = vc.normals[VIRTUAL_CONTACT_SITES.index(f"vc_{f}_dist_0")]
        angle = np.degrees(np.arccos(np.clip(pad @ vc.normals[i], -1, 1)))
        assert angle == pytest.approx(expected, abs=0.2)


@pytest.mark.parametrize("config", ["open", "random"])
def test_virtual_contacts_lie_on_their_link_surface_facing_out(hand, config):
    model = hand.model
    data = mujoco.MjData(model)
    if config == "open":
        hand.set_configuration(data, pose=np.eye(4), spread=0.0, proximal=np.zeros(3),
                               distal=np.zeros(3))
    else:
        hand.set_configuration(data, pose=np.eye(4), spread=1.0, proximal=[0.3, 0.6, 0.4],
                               distal=[0.2, 0.5, 0.7])
    vc = hand.virtual_contacts(data)
    groups = np.zeros(6, dtype=np.uint8)
    groups[3] = 1  # collision geoms only
    geomid = np.zeros(1, dtype=np.int32)
    for name, p, n in zip(VIRTUAL_CONTACT_SITES, vc.positions, vc.normals, strict=True):
        site_body = model.site_bodyid[model.site(name).id]
        # A ray from 5 mm outside along the normal must hit the contact's own link 5 mm later.
        dist = mujoco.mj_ray(model, data, p + 0.005 * n, -n, groups, 1, -1, geomid)
        assert model.geom_bodyid[geomid[0]] == site_body, name
        assert dist == pytest.approx(0.005, abs=0.001), name


def test_wrist_pose_round_trip_and_euler_inverse(hand):
    rng = np.random.default_rng(2)
    angles = rng.uniform([-3, -1.4, -3], [3, 1.4, 3], (50, 3))
    np.testing.assert_allclose(mat_to_euler_xyz(euler_xyz_to_mat(angles)), angles, atol=1e-12)
    model = mujoco.MjModel.from_xml_path(str(BARRETT_XML))
    h = BarrettHand(model)
    mount = random_pose(rng)
    h.set_mount(mount)
    np.testing.assert_allclose(h.mount(), mount, atol=1e-12)
    data = mujoco.MjData(model)
    target = mount @ pose_matrix([0.05, -0.02, 0.1], mujoco_quat([0.2, -0.3, 0.5]))
    h.set_configuration(data, pose=target)
    np.testing.assert_allclose(h.configuration(data).pose, target, atol=1e-12)
    with pytest.raises(WristSingularityError, match="set_mount"):
        h.wrist_qpos(mount @ pose_matrix([0, 0, 0], mujoco_quat([0, 1.5, 0])))


def test_moving_the_mount_in_a_scene_gives_what_solving_for_it_gives_bit_for_bit():
    """set_mount skips LAPACK when the palm's parent is a pure translation (the shake scene's
    hand hangs 0.5 m up): the same numbers, so sampled grasps and datasets do not move."""
    from graspsim.rotations import mj_mat_to_quat
    from graspsim.sim import ShakeConfig, shake_scene

    scene = shake_scene("soda_can", ShakeConfig().scene)
    h = scene.bind_hand(scene.model)
    parent = h._parent_pose()
    assert not np.array_equal(parent, np.eye(4)) and np.array_equal(parent[:3, :3], np.eye(3))
    rng = np.random.default_rng(5)
    for k in range(300):
        pose = random_pose(rng)
        if k % 3 == 0:  # axis-aligned poses: exact zeros (and their signs) in the rotation
            pose[:3, :3] = np.eye(3)[rng.permutation(3)] * rng.choice([-1.0, 1.0], 3)
        solved = np.linalg.solve(parent, pose)
        h.set_mount(pose)
        assert np.array_equal(scene.model.body_pos[h.palm_id], solved[:3, 3])
        assert np.array_equal(scene.model.body_quat[h.palm_id], mj_mat_to_quat(solved[:3, :3]))


def test_hand_attaches_with_dm_control_and_holds_a_commanded_pose():
    from dm_control import mjcf

    arena = mjcf.RootElement(model="arena")
    arena.worldbody.add("geom", type="plane", size=[1, 1, 0.1])
    body = arena.worldbody.add("body", name="object", pos=[0.3, 0, 0.05])
    body.add("freejoint")
    body.add("geom", type="box", size=[0.04, 0.04, 0.05], mass=0.5)
    mount = arena.worldbody.add("site", name="mount", pos=[0, 0, 0.3], quat=[0, 1, 0, 0])
    mount.attach(mjcf.from_path(str(BARRETT_XML)))
    physics = mjcf.Physics.from_mjcf_model(arena)
    model = physics.model.ptr
    data = mujoco.MjData(model)
    hand = BarrettHand(model, prefix="barrett/")
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    np.testing.assert_allclose(hand.mount()[:3, 3], [0, 0, 0.3], atol=1e-12)
    target = hand.mount() @ pose_matrix([0.02, 0.0, -0.05], [1, 0, 0, 0])
    mujoco.mj_forward(model, data)
    data.ctrl[hand.wrist_ctrl_ids] = hand.wrist_ctrl(target)
    for _ in range(500):
        mujoco.mj_step(model, data)
    np.testing.assert_allclose(data.xpos[hand.palm_id], target[:3, 3], atol=2e-4)
    assert warnings_raised(data) == {}
    # Virtual contacts and the numpy kinematics work under the prefix too.
    c = hand.configuration(data)
    vc = hand.virtual_contacts(data)
    ours = hand.kinematics().virtual_contacts(c.pose, c.spread, c.proximal, c.distal)
    np.testing.assert_allclose(ours.positions[0], vc.positions, atol=1e-9)
    np.testing.assert_allclose(ours.mu, vc.mu)
    assert sorted(set(vc.mu)) == [0.2, 1.0]
    with pytest.raises(Exception, match="prefix"):
        BarrettHand(model)


def test_cli_hand_info_json(capsys):
    assert main(["hand", "info", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["virtual_contacts"] == 19
    assert info["fingertip_force"] == pytest.approx(15.0)
    assert {d["name"] for d in info["dofs"]} >= {"spread", "f1_proximal", "f3_distal"}
    assert [a["name"] for a in info["actuators"]] == list(ACTUATORS)
