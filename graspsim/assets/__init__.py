"""What MuJoCo simulates: the object library and the Barrett hand."""

from graspsim.assets.objects import ObjectModel, build_user_mesh
from graspsim.assets.objects import build as build_object
from graspsim.assets.objects import load as load_object

__all__ = [
    "ObjectModel",
    "build_object",
    "build_user_mesh",
    "load_object",
]
