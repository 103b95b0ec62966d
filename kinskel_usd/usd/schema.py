"""The codeless ``KinskelJointMarkerAPI`` schema for joint markers.

Registered with usd-core's plugin registry when :mod:`kinskel_usd` is imported. The
schema files live in the project's top-level ``schemas/`` folder, shipped in the package
as ``kinskel_usd.schemas``. Files written with markers stay readable without the plugin:
every value is authored explicitly and read back by attribute name.
"""
from __future__ import annotations

from pathlib import Path

from pxr import Plug, Usd

MARKER_API = "KinskelJointMarkerAPI"
JOINT_ATTR = "kinskel:joint"
SOURCE_ATTR = "kinskel:source"
CONFIDENCE_ATTR = "kinskel:confidence"


def schema_folder():
    """The folder holding ``plugInfo.json`` and ``generatedSchema.usda``: the installed
    package's ``kinskel_usd/schemas``, or the checkout's top-level ``schemas/``."""
    package = Path(__file__).resolve().parents[1]
    for folder in (package / "schemas", package.parent / "schemas"):
        if (folder / "plugInfo.json").is_file():
            return folder
    raise FileNotFoundError(f"kinskel_usd's schema files are missing (looked in {package})")


def register():
    """Register the schema plugin (idempotent). Returns whether the schema is known."""
    Plug.Registry().RegisterPlugins(str(schema_folder()))
    return Usd.SchemaRegistry().FindAppliedAPIPrimDefinition(MARKER_API) is not None


def is_marker(prim):
    """Whether a prim is a joint marker (schema applied, or the attribute authored)."""
    return MARKER_API in prim.GetAppliedSchemas() or (
        prim.HasAttribute(JOINT_ATTR) and prim.GetAttribute(JOINT_ATTR).HasAuthoredValue())
