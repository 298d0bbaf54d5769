"""The grasp sampler: seeded, approached to contact, two fingers on, table spared; the plausible
strategy's rules (principal-axis approaches, spannable widths, opposition, centre of mass)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from graspsim.errors import ConfigError
from graspsim.sim import ShakeConfig, TrialRunner, check_grasp, plausible, shake_scene
from graspsim.sim.closed import ClosedGrasp
from graspsim.sim.config import SPREAD_PRESET_KEYS, SamplerConfig
from graspsim.sim.grasp import Grasp
from graspsim.sim.sampling import GraspSampler, SamplingError


def _sampler(name, **config):
    runner = TrialRunner(shake_scene(name), ShakeConfig())
    return GraspSampler(runner, SamplerConfig(**config))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["soda_can", "pitcher", "cd_case"])
def test_sampled_grasps_touch_with_two_fingers_and_spare_the_table(name):
    sampler = _sampler(name)
    for i in range(2):
        sampled = sampler.sample(np.random.default_rng([3, i]), name=f"g{i}")
        assert len(sampled.fingers) >= 2 and sampled.attempts >= 1
        closed = sampled.closed
        touching = {link[:2] for link in closed.contact_links if link.startswith("f")}
        assert touching == set(sampled.fingers)
        assert all(link.endswith("_distal") for link in closed.table_links)
        check_grasp(sampled.grasp)  # palm outside the object
        assert 0.0 <= sampled.grasp.spread <= np.pi
        assert sampled.grasp.name == f"g{i}"


@pytest.mark.slow
def test_approach_stops_just_short_of_first_contact():
    sampler = _sampler("soda_can", strategy="broad", curl_probability=0.0)
    rng = np.random.default_rng(11)
    for _ in range(5):
        proposal = sampler.propose(rng)
        if proposal is None:
            continue
        pose, spread, curl = proposal
        rot, approach = pose[:3, :3], pose[:3, 2]
        assert curl == 0.0
        # free where it stops (standoff 5 mm), touching 6 mm further along the approach
        assert not sampler._touches(rot, pose[:3, 3], spread, curl)
        assert sampler._touches(rot, pose[:3, 3] + 0.006 * approach, spread, curl)
        assert approach[2] <= 1e-9  # never from below the table
        break
    else:
        pytest.fail("no proposal touched the can")


def test_the_same_seed_gives_the_same_grasp():
    sampler = _sampler("water_bottle")
    a = sampler.sample(np.random.default_rng([0, 1]))
    b = sampler.sample(np.random.default_rng([0, 1]))
    assert a.grasp == b.grasp and a.attempts == b.attempts
    c = sampler.sample(np.random.default_rng([0, 2]))
    assert c.grasp != a.grasp


def test_kinematic_autograsp_reaches_a_can_from_the_side_and_nothing_from_far_away():
    sampler = _sampler("soda_can")
    pose = np.eye(4)
    pose[:3, :3] = [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]  # approach along +x, fingers around z
    pose[:3, 3] = [-0.043, 0.0, 0.061]
    assert len(sampler.fingers_reaching(pose, 0.0, 0.0)) == 3
    pose[:3, 3] = [-0.3, 0.0, 0.061]
    assert sampler.fingers_reaching(pose, 0.0, 0.0) == ()


def test_sampler_config_refuses_bad_values_and_an_impossible_budget():
    with pytest.raises(ConfigError, match="unknown sampler setting"):
        SamplerConfig.from_dict({"elevation": 3})
    with pytest.raises(ConfigError, match="min_elevation: must be >= 0"):
        SamplerConfig(min_elevation=-10.0)
    with pytest.raises(ConfigError, match="probabilities"):
        SamplerConfig(spreads=((0.0, 0.8), (60.0, 0.5)))
    with pytest.raises(ConfigError, match=r"\[sampler\] require_antipodal: expected true or"):
        SamplerConfig(require_antipodal="no")
    with pytest.raises(ConfigError, match=r"\[sampler\] approach_jitter: expected a finite"):
        SamplerConfig(approach_jitter=float("nan"))
    with pytest.raises(ConfigError, match=r"\[sampler\] max_attempts: expected a whole"):
        SamplerConfig.from_dict({"max_attempts": 2.5})
    cfg = SamplerConfig.from_dict({"preshapes": [[0, 0.5]], "curl_range": [0.2, 0.4]})
    assert cfg.spreads == ((0.0, 0.5),) and SamplerConfig.from_dict(cfg.to_dict()) == cfg
    sampler = _sampler("cd_case", max_attempts=1, min_elevation=0.0, max_elevation=0.0)
    with pytest.raises(SamplingError, match="no acceptable grasp of cd_case in 1 candidates"):
        sampler.sample(np.random.default_rng(0))


def test_plausible_is_the_default_and_broad_is_kept():
    assert SamplerConfig().strategy == "plausible"
    assert SamplerConfig.from_dict({"strategy": "broad"}).strategy == "broad"
    with pytest.raises(ConfigError, match="strategy must be one of"):
        SamplerConfig(strategy="random")
    with pytest.raises(ConfigError, match="min_width"):
        SamplerConfig(min_width=0.3, max_width=0.2)
    cfg = SamplerConfig.from_dict({"wrap_preshapes": [[0, 1.0]]})
    assert cfg.wrap_spreads == ((0.0, 1.0),) and SamplerConfig.from_dict(cfg.to_dict()) == cfg


def test_spread_presets_keep_their_toml_keys_and_take_the_attribute_names_too():
    """``preshapes`` & co. are the TOML keys (to_dict writes them: the config hash stays);
    the attribute names ``spreads`` & co. are accepted as well, one of the two per setting."""
    default = SamplerConfig().to_dict()
    assert {"preshapes", "wrap_preshapes", "end_preshapes"} <= set(default)
    assert not set(SPREAD_PRESET_KEYS.values()) & set(default)
    by_key = SamplerConfig.from_dict({"end_preshapes": [[30, 0.5]]})
    by_attribute = SamplerConfig.from_dict({"end_spreads": [[30, 0.5]]})
    assert by_key == by_attribute and by_key.end_spreads == ((30.0, 0.5),)
    assert by_key.to_dict()["end_preshapes"] == [[30.0, 0.5]]
    with pytest.raises(ConfigError, match="one setting"):
        SamplerConfig.from_dict({"preshapes": [[0, 0.5]], "spreads": [[0, 0.5]]})
    with pytest.raises(ConfigError, match=r"sampler preshapes \(spreads\) must be"):
        SamplerConfig(spreads=((0.0, 1.5),))


def _approaches(name, n=40, seed=0):
    sampler = _sampler(name)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        proposal = sampler.propose(rng)
        if proposal is not None:
            out.append(proposal)
    return sampler, out


def test_elongated_objects_are_wrapped_round_their_long_axis():
    sampler, proposals = _approaches("water_bottle")
    e1 = sampler.axes[0]
    assert len(proposals) > 10
    for pose, _spread, curl in proposals:
        approach, closing = pose[:3, 2], pose[:3, 1]
        # perpendicular to the bottle's axis, up to the jitter (10 deg sd, 4 sd allowed)
        assert abs(np.dot(approach, e1)) < np.sin(np.deg2rad(40))
        # its 210 mm length is beyond the hand's span: the fingers close across the body, up
        # to the roll jitter (15 deg sd, 4 sd allowed)
        assert abs(np.dot(closing, e1)) < np.sin(np.deg2rad(60))
        assert approach[2] <= 1e-9  # never from below
        assert curl == 0.0 or 0.3 <= curl <= 1.2


def test_flat_objects_are_approached_onto_their_broad_face():
    sampler, proposals = _approaches("cd_case")
    assert proposals
    for pose, _, _ in proposals:
        assert pose[2, 2] < -np.cos(np.deg2rad(40))  # from above, along -e3


def test_compact_objects_also_get_end_approaches():
    sampler, proposals = _approaches("martini_glass", n=60)
    along = [abs(np.dot(pose[:3, 2], sampler.axes[0])) > np.cos(np.deg2rad(40))
             for pose, _, _ in proposals]
    assert any(along) and not all(along)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["water_bottle", "cereal_box", "remote"])
def test_plausible_grasps_oppose_and_stay_near_the_centre_of_mass(name):
    sampler = _sampler(name)
    obj = sampler.scene.object
    for i in range(3):
        sampled = sampler.sample(np.random.default_rng([7, i]))
        closed = sampled.closed
        assert sampler.plausible_reasons(closed) == []
        assert plausible.antipodal(closed.contact_points, closed.contact_normals,
                                   closed.contact_links, obj.friction)
        rot = closed.object_pose[:3, :3]
        com = rot @ obj.com + closed.object_pose[:3, 3]
        offset = np.dot(closed.contact_points.mean(axis=0) - com, rot @ obj.principal_axes[0])
        assert abs(offset) <= 0.25 * obj.principal_extents[0]
        if sampled.grasp.preshape[0] == 0.0:  # a power grasp: the palm on the object
            assert plausible.palm_gap(closed, obj.mesh) <= 0.02


def test_antipodal_pairs_face_each_other_within_the_friction_cone():
    points = np.array([[0.0, -0.03, 0.0], [0.0, 0.03, 0.0]])
    opposed = np.array([[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]])
    assert plausible.antipodal(points, opposed, ("f1_distal", "f3_distal"), 0.5)
    assert not plausible.antipodal(points, opposed, ("f1_distal", "f1_distal"), 0.5)
    # normals tilted 40 deg off the line between the contacts: inside a cone of mu 1
    # (45 deg), outside one of mu 0.5 (26.6 deg)
    t = np.deg2rad(40)
    tilted = np.array([[0.0, np.cos(t), np.sin(t)], [0.0, -np.cos(t), np.sin(t)]])
    assert plausible.antipodal(points, tilted, ("f1_distal", "f3_distal"), 1.0)
    assert not plausible.antipodal(points, tilted, ("f1_distal", "f3_distal"), 0.5)


def test_palm_gap_of_a_palm_10_mm_from_a_box_face():
    box = trimesh.creation.box(extents=[0.2, 0.2, 0.1])  # top face at z = 0.05
    palm = np.eye(4)
    palm[:3, :3] = [[1, 0, 0], [0, -1, 0], [0, 0, -1]]  # palm +z pointing down
    palm[:3, 3] = [0.0, 0.0, 0.06]
    closed = ClosedGrasp(Grasp("soda_can", (0, 0, 0.2), (1, 0, 0, 0)), palm, np.eye(4), 0.0,
                         np.zeros(3), np.zeros(3), np.zeros((3, 3)), np.zeros((0, 3)),
                         np.zeros((0, 3)), np.zeros(0), ())
    assert plausible.palm_gap(closed, box) == pytest.approx(0.01, abs=1e-9)
    palm[:3, 3] = [0.0, 0.0, 0.04]  # pressed into the box
    assert plausible.palm_gap(closed, box) == 0.0
    palm[:3, 3] = [0.5, 0.0, 0.06]  # beside it: no ray hits
    assert plausible.palm_gap(closed, box) == float("inf")


def test_the_can_is_never_closed_along_its_axis():
    sampler, proposals = _approaches("soda_can", n=60)
    e1 = sampler.axes[0]
    assert len(proposals) > 20
    # 122 mm is within the hand's span, but a person does not close on the two rims
    assert all(abs(np.dot(pose[:3, 1], e1)) < np.sin(np.deg2rad(60)) for pose, _, _ in proposals)


def _closed(sampler, points, normals, links, preshape=0.0, palm_z=None):
    """A synthetic closed grasp of the sampler's object at rest (world frame)."""
    rest = sampler.scene.object_pose
    palm = np.eye(4)
    palm[:3, :3] = [[1, 0, 0], [0, -1, 0], [0, 0, -1]]  # palm +z pointing down
    top = float(np.max(sampler.scene.object.mesh.vertices[:, 2])) + rest[2, 3]
    palm[:3, 3] = [sampler.com[0], sampler.com[1], top + (palm_z or 0.0)]
    return ClosedGrasp(Grasp(sampler.scene.object.name, (0, 0, 0.3), (1, 0, 0, 0),
                             preshape=(preshape,) * 3), palm, rest, 0.0, np.zeros(3),
                       np.zeros(3), np.zeros((3, 3)), np.asarray(points, float),
                       np.asarray(normals, float), np.ones(len(points)), tuple(links))


def test_plausibility_rules_reject_what_a_person_would_not_keep():
    sampler = _sampler("soda_can")
    c = sampler.com
    side = [[c[0] - 0.033, c[1], c[2]], [c[0] + 0.033, c[1], c[2]]]
    opposed = [[1, 0, 0], [-1, 0, 0]]
    good = _closed(sampler, side, opposed, ("f3_distal", "f1_distal"), preshape=0.5)
    assert sampler.plausible_reasons(good) == []
    same_side = _closed(sampler, side, [[1, 0, 0], [1, 0, 0]], ("f3_distal", "f1_distal"),
                        preshape=0.5)
    assert any("face each other" in r for r in sampler.plausible_reasons(same_side))
    high = [[p[0], p[1], p[2] + 0.05] for p in side]  # 50 mm above the com: > 25% of 122 mm
    assert any("centre of mass" in r for r in sampler.plausible_reasons(
        _closed(sampler, high, opposed, ("f3_distal", "f1_distal"), preshape=0.5)))
    far = _closed(sampler, side, opposed, ("f3_distal", "f1_distal"), palm_z=0.03)
    assert any("power grasp whose palm is 30 mm" in r for r in sampler.plausible_reasons(far))
    near = _closed(sampler, side, opposed, ("f3_distal", "f1_distal"), palm_z=0.01)
    assert sampler.plausible_reasons(near) == []
