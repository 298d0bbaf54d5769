"""The contacts between the hand and the rest of the scene, read from MuJoCo's contact list."""

from __future__ import annotations

from collections.abc import Iterator

import mujoco


def hand_contacts(data: mujoco.MjData, hand_geoms) -> Iterator[tuple[int, int, int, float]]:
    """(contact index, hand geom, other geom, sign) of each contact in ``data`` between a geom
    in ``hand_geoms`` (a set of ids) and one that is not (the hand's contacts with itself are
    left out), in MuJoCo's order. ``sign`` is +1.0 when the hand geom is the contact's geom1,
    whose normal (``contact.frame[:3]``) points from it to the other, else -1.0: ``sign *``
    the normal points from the hand into the other geom."""
    geom = data.contact.geom
    for i in range(data.ncon):
        g1, g2 = int(geom[i, 0]), int(geom[i, 1])
        if g1 in hand_geoms:
            if g2 not in hand_geoms:
                yield i, g1, g2, 1.0
        elif g2 in hand_geoms:
            yield i, g2, g1, -1.0


def penetrating_contacts(data: mujoco.MjData, hand_geoms) -> Iterator[tuple[int, int]]:
    """(hand geom, other geom) of the contacts in ``data`` between a hand geom and anything
    else that penetrate (dist < 0)."""
    dist = data.contact.dist
    for i, hand, other, _ in hand_contacts(data, hand_geoms):
        if dist[i] < 0:
            yield hand, other
