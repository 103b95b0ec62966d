"""The only package that imports ``pxr``: reading meshes and markers, writing UsdSkel.

Importing it registers the ``KinskelJointMarkerAPI`` schema with usd-core (idempotent).
"""
from .schema import register as _register_schema

_register_schema()
