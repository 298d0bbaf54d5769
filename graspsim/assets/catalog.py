"""The thesis' nine objects: what each is, how heavy, what it is made of, how to decompose it.

Physical friction (``friction``) is the sliding coefficient of the Barrett's rubber-like pads on the
object's material, the value MuJoCo uses for every contact of the object (its geoms carry
``priority="1"``, so their friction wins over the hand's and the table's). Dry rubber on rigid
plastics, cardboard, painted metal and glass is typically 0.5-1.0 (engineering handbooks); the
values below sit in that range. ``graspit_mu`` is GraspIt!'s own static friction table
(``World::setDefaults`` in GraspIt!'s ``src/world.cpp``) for the object's material against the
Barrett's links ("wood"), used by the surrogate energies only.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import trimesh

from graspsim.assets import shapes
from graspsim.assets.decompose import DecompositionParams

#: GraspIt! static friction of the Barrett's links ("wood") against each material.
GRASPIT_MU = {"plastic": 0.4, "wood": 0.4, "metal": 0.3, "glass": 0.25, "rubber": 1.0}

#: Physical sliding friction of the hand's rubber pads on each material (MuJoCo).
PAD_FRICTION = {"plastic": 0.8, "cardboard": 0.7, "metal": 0.6, "glass": 0.7}


@dataclasses.dataclass(frozen=True)
class ObjectSpec:
    """Everything needed to build one object.

    size_mm : (3,) the stated outer size in the design frame (x, y, z), millimetres; the mesh's
        bounding box must match it within 5%.
    notes : derivation log entries for the object's README, in order.
    riser : None, or (x, y, z) metres: the object is presented on a box post of this size
        standing on the table, centred under its centre of mass (its resting pose rises by z),
        so that fingers can close under the edges of a flat object (see :data:`RISER_NOTE`).
    scale : the factor the source mesh was scaled by to metres (1 for the built-in objects,
        whose meshes are made in metres; ``--scale`` for a user's mesh).
    """

    name: str
    builder: Callable[[], trimesh.Trimesh] | None
    mass: float
    material: str
    graspit_material: str
    size_mm: tuple[float, float, float]
    description: str
    notes: tuple[str, ...] = ()
    decomposition: DecompositionParams = DecompositionParams()
    rgba: tuple[float, float, float, float] = (0.7, 0.7, 0.7, 1.0)
    riser: tuple[float, float, float] | None = None
    scale: float = 1.0

    @property
    def friction(self) -> float:
        """MuJoCo sliding friction of the object's material against the hand's pads."""
        return PAD_FRICTION[self.material]

    @property
    def graspit_mu(self) -> float:
        """GraspIt!'s friction coefficient of the object's GraspIt! material."""
        return GRASPIT_MU[self.graspit_material]


#: Why the flat objects stand on a riser (their READMEs' derivation logs quote it).
RISER_NOTE = (
    "Presented on a riser: lying on the table, a flat object's edges leave the fingertips no "
    "room to pass under them (the table is in the way), and physical grasp tests raise flat "
    "objects on a stand or post for the same reason. The riser is a box post narrower than the "
    "object, centred under its centre of mass, so the fingers close around the overhanging "
    "edges, and 150 mm tall, more than a finger's 125 mm reach, so fingers sweeping past the "
    "edges close under the object instead of jamming on the table (of 100 seeded CD-case "
    "candidates, 9 ended with fewer than two fingers on the case on a 60 mm riser and 1 on the "
    "150 mm one; the remote's were 144 and 139 of 200: fingers that pass under its 50 mm "
    "width close on the post). The object's frame and grasps are unchanged: the whole object "
    "is only raised by the riser's height.")

FINE = DecompositionParams(threshold=0.03)  # thin, curved parts: coil wire, pitcher handle

CATALOG: dict[str, ObjectSpec] = {
    spec.name: spec
    for spec in [
        ObjectSpec(
            "cd_case", shapes.cd_case, 0.10, "plastic", "plastic", (142, 125, 10),
            "CD jewel case lying flat",
            ("Size: a standard jewel case is 142 x 125 x 10 mm (ECMA-130 packaging).",
             "Mass 0.10 kg: a case with its disc and booklet (about 80 g + 16 g).",
             "Edges rounded by 1.5 mm: the real case's edges are not sharp, and sharp hull "
             "corners make stiff contacts.",
             "Riser 60 x 60 x 150 mm (below): the three-finger grasp under the edges (reference "
             "'tripod') held 0 of 10 trials flat on the table (never lifted) and 10 of 10 on the "
             "riser (seed 0)."),
            rgba=(0.75, 0.85, 0.95, 0.6),
            riser=(0.06, 0.06, 0.15),
        ),
        ObjectSpec(
            "cereal_box", shapes.cereal_box, 0.45, "cardboard", "wood", (190, 70, 270),
            "cereal box standing upright",
            ("Size: a 375 g family-size box is about 190 x 70 x 270 mm.",
             "Mass 0.45 kg: 375 g of cereal plus about 75 g of cardboard and bag.",
             "Inertia from a uniform solid: the cereal fills the box."),
            rgba=(0.9, 0.6, 0.2, 1.0),
        ),
        ObjectSpec(
            "coil", shapes.coil, 0.30, "metal", "metal", (80, 80, 110),
            "helical coil of round wire standing on its end",
            ("Helix of 12 mm wire, 80 mm outer diameter, 5 turns over 110 mm (pitch 19.6 mm).",
             "Mass 0.30 kg: the wire's volume (1.17e-4 m^3) at 2,570 kg/m^3, an aluminium "
             "cable or light spring.",
             "Decomposed at threshold 0.03: at CoACD's default 0.05 about 11% of the hulls lie "
             "outside the wire (measured with CoACD 1.0.14 on a 4,800-triangle coil of this "
             "size; 4.5% at 0.03)."),
            decomposition=FINE,
            rgba=(0.6, 0.6, 0.65, 1.0),
        ),
        ObjectSpec(
            "pitcher", shapes.pitcher, 0.60, "plastic", "plastic", (179, 120, 200),
            "lidded plastic pitcher with spout and handle loop",
            ("Body 120 mm across at the base tapering to 98 mm at the lid, 200 mm tall; the "
             "spout adds 24 mm at +x and the handle 46 mm at -x, so the box is 179 x 120 x 200 mm.",
             "Lidded (closed top) so that the mesh is a solid; the handle loop keeps a hole "
             "about 25 mm wide and 70 mm tall that a finger can pass through.",
             "Mass 0.60 kg: an empty 2 l plastic pitcher with lid (0.3-0.6 kg); inertia from a "
             "uniform solid underestimates a thin-walled shell's, a choice kept for simplicity.",
             "Decomposed at threshold 0.03 so that the handle keeps its hole."),
            decomposition=FINE,
            rgba=(0.3, 0.55, 0.85, 1.0),
        ),
        ObjectSpec(
            "remote", shapes.remote, 0.12, "plastic", "plastic", (180, 50, 22),
            "TV remote lying flat",
            ("Rounded box 180 x 50 x 22 mm, edges rounded by 8 mm, as a common TV remote.",
             "Mass 0.12 kg with two AA cells.",
             "Riser 80 x 24 x 150 mm (below): the end pinch (reference 'end_pinch') held 0 of 10 "
             "trials flat on the table (slipped) and 10 of 10 on the riser; the top wrap 5 and "
             "9 of 10 (seed 0)."),
            rgba=(0.15, 0.15, 0.15, 1.0),
            riser=(0.08, 0.024, 0.15),
        ),
        ObjectSpec(
            "soap_dispenser", shapes.soap_dispenser, 0.35, "plastic", "plastic", (75, 50, 185),
            "oval pump bottle of liquid soap",
            ("Oval bottle 75 x 50 x 140 mm with a rounded base and shoulder.",
             "Pump 45 mm: collar (28 mm), stem (10 mm), head (26 mm) with a 30 mm nozzle to +x.",
             "Mass 0.35 kg: a 300 ml bottle, mostly full."),
            decomposition=FINE,
            rgba=(0.95, 0.9, 0.5, 1.0),
        ),
        ObjectSpec(
            "soda_can", shapes.soda_can, 0.35, "metal", "metal", (66, 66, 122),
            "12 oz aluminium soda can, full",
            ("Diameter 66 mm, height 122 mm (the 355 ml standard can).",
             "Rims: a 50 mm standing ring under a 4 mm dome, a necked top and a 54 mm lid rim "
             "raised 3 mm above the lid.",
             "Mass 0.35 kg: 355 ml of drink plus a 15 g can (full cans weigh 0.37-0.39 kg; "
             "0.35 kg as the issue suggests).",
             "Decomposition capped at 6 parts: uncapped, CoACD cut the rims and the 4 mm base "
             "dome into 21 parts, 55 contacts with the table and a third of the speed; capped, "
             "the dome and lid recess are filled (about 3% of the hulls' volume)."),
            decomposition=DecompositionParams(threshold=0.05, max_convex_hull=6),
            rgba=(0.8, 0.1, 0.1, 1.0),
        ),
        ObjectSpec(
            "water_bottle", shapes.water_bottle, 0.50, "plastic", "plastic", (65, 65, 210),
            "500 ml PET water bottle, full, capped",
            ("Diameter 65 mm, 210 mm tall; body to 140 mm, shoulder to a 26 mm neck, 30 mm cap.",
             "Mass 0.50 kg: 500 ml of water plus about 15 g of PET and cap (rounded)."),
            rgba=(0.6, 0.8, 1.0, 0.7),
        ),
        ObjectSpec(
            "martini_glass", shapes.martini_glass, 0.20, "glass", "glass", (115, 115, 170),
            "martini glass standing on its foot",
            ("Foot 80 mm across and 3-5 mm thick, stem 9 mm x 90 mm, conical bowl 115 mm "
             "across and 75 mm deep.",
             "Bowl modelled solid: its outside is the glass's, and a 2 mm shell would need "
             "many more convex parts for the same grasps.",
             "Mass 0.20 kg: a 20 cl martini glass, empty (0.15-0.25 kg).",
             "Inertia from a uniform solid: the real glass has more of its mass in the foot, "
             "so the model is slightly more top-heavy than the real one."),
            decomposition=FINE,
            rgba=(0.85, 0.95, 0.95, 0.5),
        ),
    ]
}
