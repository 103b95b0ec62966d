"""kinskel_usd: skeletons inside human meshes from a few surface markers, as UsdSkel.

Importing the package registers the ``KinskelJointMarkerAPI`` schema with usd-core;
nothing else runs at import.
"""
from .api import (RetargetResult, RigResult, animate_file, demo, import_mesh, pose_file, retarget,
                  retarget_file, rig, rig_file)
from .errors import BadInputError, ContractionError, KinskelError
from .model import Markers, PolygonMesh, Skeleton, SkinWeights
from .options import ContractionOptions, RigOptions
from .usd.schema import register as _register_schema

_register_schema()

__version__ = "0.1.0"
__all__ = [
    "rig", "rig_file", "import_mesh", "RigResult", "retarget", "retarget_file", "pose_file",
    "animate_file", "demo", "RetargetResult",
    "KinskelError", "BadInputError", "ContractionError",
    "Markers", "PolygonMesh", "Skeleton", "SkinWeights",
    "ContractionOptions", "RigOptions",
]
