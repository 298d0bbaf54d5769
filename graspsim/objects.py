"""The object library's public face: ``graspsim.objects.load(name_or_path)``.

See :mod:`graspsim.assets.objects` for the pipeline (mesh -> repair -> CoACD -> MJCF).
"""

from graspsim.assets.objects import (
    ObjectModel,
    build,
    build_user_mesh,
    builtin_names,
    load,
    user_names,
)

__all__ = ["ObjectModel", "build", "build_user_mesh", "builtin_names", "load", "user_names"]
