"""kinskel_usd: skeletons inside human meshes from a few surface markers, as UsdSkel.

The public API is imported lazily: ``import kinskel_usd`` loads neither the API nor
``pxr``, so the core (:mod:`kinskel_usd.geometry`, :mod:`kinskel_usd.motion`, the rig
runner in :mod:`kinskel_usd.pipeline`) imports and runs where usd-core is not installed.
The ``KinskelJointMarkerAPI`` schema is registered with usd-core when
:mod:`kinskel_usd.usd` is first imported (by any call that reads or writes USD).
"""
from importlib import import_module

__version__ = "0.1.0"

#: public name -> the module that defines it
_EXPORTS = {
    **{name: ".api" for name in ("rig", "rig_file", "import_mesh")},
    **{name: ".animation" for name in ("retarget", "retarget_file", "animate_file", "pose_file",
                                       "demo")},
    **{name: ".proposing" for name in ("propose_markers", "propose_markers_file")},
    "batch": ".batch_run",
    **{name: ".results" for name in ("RigResult", "MarkersResult", "RetargetResult",
                                     "AnimateResult", "ImportResult", "PoseResult",
                                     "DemoResult")},
    **{name: ".errors" for name in ("KinskelError", "BadInputError", "ContractionError",
                                    "NotHumanoidError")},
    **{name: ".model" for name in ("Markers", "PolygonMesh", "Skeleton", "SkinWeights")},
    **{name: ".options" for name in ("ContractionOptions", "RigOptions")},
}
__all__ = sorted(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        value = getattr(import_module(_EXPORTS[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + __all__)
