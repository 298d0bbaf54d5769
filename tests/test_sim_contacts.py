"""The hand's contacts: which pairs count, and the sign that turns a normal from the hand out."""

from __future__ import annotations

import mujoco
import numpy as np

from graspsim.sim.contacts import hand_contacts, penetrating_contacts

SCENE = """
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body pos="0 0 0.049"><freejoint/><geom name="finger" type="box" size="0.05 0.05 0.05"/></body>
    <body pos="0.099 0 0.049"><freejoint/><geom name="palm" type="box" size="0.05 0.05 0.05"/>
    </body>
  </worldbody>
</mujoco>
"""


def test_only_hand_to_other_contacts_count_with_a_sign_pointing_out_of_the_hand():
    model = mujoco.MjModel.from_xml_string(SCENE)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    floor, finger, palm = (model.geom(n).id for n in ("floor", "finger", "palm"))
    hand = {finger, palm}
    found = list(hand_contacts(data, hand))
    assert data.ncon > len(found)  # the finger-palm contact is the hand's own: left out
    assert {(h, o) for _, h, o, _ in found} == {(finger, floor), (palm, floor)}
    for i, h, other, sign in found:
        normal = sign * data.contact.frame[i, :3]
        # from the hand geom into the floor: downwards
        assert normal[2] < -0.99 and h in hand and other not in hand
    assert set(penetrating_contacts(data, hand)) == {(finger, floor), (palm, floor)}
    # seen from the floor, the same contacts turn round
    assert all(sign * data.contact.frame[i, 2] > 0.99 for i, _, _, sign in
               hand_contacts(data, {floor}))
    assert not list(penetrating_contacts(data, set())) and np.all(data.contact.dist < 0)
