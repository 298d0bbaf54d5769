"""The plausible-grasp sampler: seeded, approached to contact, two fingers on, table spared."""

from __future__ import annotations

import numpy as np
import pytest

from graspsim.errors import ConfigError
from graspsim.sim import ShakeConfig, TrialRunner, check_grasp, shake_scene
from graspsim.sim.sampling import GraspSampler, SamplerConfig, SamplingError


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
    sampler = _sampler("soda_can", curl_probability=0.0)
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
    with pytest.raises(ConfigError, match="below the table"):
        SamplerConfig(min_elevation=-10.0)
    with pytest.raises(ConfigError, match="probabilities"):
        SamplerConfig(preshapes=((0.0, 0.8), (60.0, 0.5)))
    cfg = SamplerConfig.from_dict({"preshapes": [[0, 0.5]], "curl_range": [0.2, 0.4]})
    assert cfg.preshapes == ((0.0, 0.5),) and SamplerConfig.from_dict(cfg.to_dict()) == cfg
    sampler = _sampler("cd_case", max_attempts=1, min_elevation=0.0, max_elevation=0.0)
    with pytest.raises(SamplingError, match="no acceptable grasp of cd_case in 1 candidates"):
        sampler.sample(np.random.default_rng(0))
