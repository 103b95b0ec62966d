"""The only package that imports ``pxr``: reading meshes and markers, writing UsdSkel."""
