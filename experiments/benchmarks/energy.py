"""Benchmark: batched contact-energy scoring of hand states, against a naive trimesh baseline.

On one core (BLAS threads pinned to 1), for each of the nine objects: ``STATES`` random hand
states around the object (``graspsim.scoring.batch.sample_hand_states``: palms facing the surface
0-60 mm out, random spread and finger angles) scored by ``batch_energies(kind="contact")``:
forward kinematics of the 19 virtual contacts, the signed-distance grids and exact mesh queries
near the surface, the energy. The baseline scores ``BASELINE_STATES`` of the same states the naive
way: the same kinematics, then ``trimesh.proximity.closest_point`` on each state's 19 contacts.

The baseline's closest points are exact, so the run also reports how far graspsim's distances and
directions are from them on those contacts (``distance_error_mm``, ``direction_error_deg``) and
the largest difference of the two energies.

Prints one JSON line: ``states_per_s``, ``baseline_states_per_s``, ``ratio`` and the errors.

    .venv/bin/python experiments/benchmarks/energy.py [--states N] [--baseline-states M]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import trimesh  # noqa: E402

from graspsim.assets import objects  # noqa: E402
from graspsim.assets.geometry import inside_mesh  # noqa: E402
from graspsim.assets.kinematics import HandKinematics  # noqa: E402
from graspsim.scoring.batch import (  # noqa: E402
    batch_energies,
    sample_hand_states,
    virtual_contact_state,
)
from graspsim.scoring.distance import object_surface  # noqa: E402
from graspsim.scoring.energy import contact_energy, contact_offsets  # noqa: E402


def naive_contact_energy(mesh, kin, poses, spread, proximal, distal):
    """Per state: kinematics, then trimesh's closest point for each of its 19 contacts."""
    energies, closest_all = [], []
    for i in range(len(poses)):
        vc = kin.virtual_contacts(poses[i], spread[i], proximal[i], distal[i])
        points = vc.positions[0]
        closest, _, faces = trimesh.proximity.closest_point(mesh, points)
        dist, direction = contact_offsets(points, closest, mesh.face_normals[faces])
        energies.append(contact_energy(dist, direction, vc.normals[0]))
        closest_all.append(closest)
    return np.asarray(energies), np.asarray(closest_all)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--states", type=int, default=20000, help="states per object")
    parser.add_argument("--baseline-states", type=int, default=100, help="baseline states per "
                        "object (trimesh is slow)")
    args = parser.parse_args()
    kin = HandKinematics.default()
    total_states = total_time = 0.0
    base_states = base_time = 0.0
    dist_err, dir_err, energy_diff = [], [], []
    per_object = {}
    for name in objects.builtin_names():
        obj = objects.load(name)
        object_surface(obj)  # load the cached grids outside the timing
        s = sample_hand_states(obj, args.states, seed=7)
        start = time.perf_counter()
        energies = batch_energies(obj, s["poses"], s["spread"], s["proximal"], s["distal"])
        elapsed = time.perf_counter() - start
        total_states += args.states
        total_time += elapsed

        m = args.baseline_states
        sub = {k: v[:m] for k, v in s.items()}
        start = time.perf_counter()
        naive, closest = naive_contact_energy(obj.mesh, kin, sub["poses"], sub["spread"],
                                              sub["proximal"], sub["distal"])
        base_elapsed = time.perf_counter() - start
        base_states += m
        base_time += base_elapsed

        state = virtual_contact_state(obj, sub["poses"], sub["spread"], sub["proximal"],
                                      sub["distal"], kin)
        points = state.positions.reshape(-1, 3)
        exact_d = np.linalg.norm(closest.reshape(-1, 3) - points, axis=1)
        dist_err.append(np.abs(state.distance.reshape(-1) - exact_d) * 1000.0)
        inside = inside_mesh(obj.mesh.vertices, obj.mesh.faces, points)
        ref = (closest.reshape(-1, 3) - points) * np.where(inside, -1.0, 1.0)[:, None]
        keep = exact_d > 1e-6
        ref = ref[keep] / exact_d[keep, None]
        cos = np.clip(np.einsum("ij,ij->i", ref, state.direction.reshape(-1, 3)[keep]), -1, 1)
        dir_err.append(np.degrees(np.arccos(cos)))
        # the naive energy keeps GraspIt!'s literal direction inside the object: compare outside
        outside_states = ~state.inside.any(axis=1)
        energy_diff.append(np.abs(energies[:m] - naive)[outside_states])
        per_object[name] = {"states_per_s": round(args.states / elapsed),
                            "baseline_states_per_s": round(m / base_elapsed, 1)}
    dist_err, dir_err, energy_diff = (np.concatenate(x) for x in (dist_err, dir_err, energy_diff))
    rate, base = total_states / total_time, base_states / base_time
    print(json.dumps({
        "benchmark": "energy",
        "states_per_s": round(rate),
        "baseline_states_per_s": round(base, 1),
        "ratio": round(rate / base, 1),
        "contacts_per_state": 19,
        "distance_error_mm": {"mean": round(float(dist_err.mean()), 4),
                              "p99": round(float(np.percentile(dist_err, 99)), 4),
                              "max": round(float(dist_err.max()), 4)},
        "direction_error_deg": {"mean": round(float(dir_err.mean()), 3),
                                "p99": round(float(np.percentile(dir_err, 99)), 3),
                                "max": round(float(dir_err.max()), 3)},
        "max_energy_difference_outside": round(float(energy_diff.max()), 4),
        "per_object": per_object,
    }))


if __name__ == "__main__":
    main()
