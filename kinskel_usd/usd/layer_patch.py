"""Saving an output as a copy of its input, brought to the output's content spec by spec.

usd-core writes a new usdc by packing and compressing every value again, and its integer
compression is slow on some index patterns: the 5.1M face-vertex indices of the
856k-vertex scan in ``benchmarks/bench_scale.py`` take 1.84 s to write (0.23 s shuffled).
A usdc layer opened from a file and saved again appends only what changed and keeps the
rest as it is stored. So a usdc output of a usdc input is written as a byte copy of the
input, opened, given every field of every prim and property of the authored layer that
differs (new specs copied, specs gone removed), and saved: 0.03 s of crate writing at 856k
instead of 1.9 s.

The result holds the authored layer's content exactly, field for field (its properties in
the order they were authored, which a stage does not show); where that cannot be mirrored
(variants, prims' children in another order), :func:`save_as_patched_copy` says so and the
caller writes the layer anew.
"""
from __future__ import annotations

import shutil

from pxr import Sdf, Tf

#: The first bytes of a usdc (crate) file.
CRATE_MAGIC = b"PXR-USDC"


def is_crate_file(path):
    """Whether ``path`` is a usdc (crate) file, whatever its suffix."""
    try:
        with open(path, "rb") as stream:
            return stream.read(len(CRATE_MAGIC)) == CRATE_MAGIC
    except OSError:
        return False


def save_as_patched_copy(layer, source, target):
    """Write ``layer``'s content to the usdc file ``target`` as a copy of the usdc file
    ``source`` patched to match it.

    Returns False (``target`` then holds nothing to keep) when ``source`` is not a usdc
    file or the layer has what a patch does not mirror: variants, or a prim's children in
    another order than in the copy.
    """
    if not is_crate_file(source):
        return False
    wanted = _spec_paths(layer)
    if _has_variants(wanted):
        return False
    shutil.copyfile(source, target)
    copy = Sdf.Layer.FindOrOpen(str(target))
    if copy is None:
        return False
    present = _spec_paths(copy)
    if _has_variants(present):
        return False
    try:
        with Sdf.ChangeBlock():
            _patch(copy, layer, wanted, present)
        if not _same_order(copy, layer, wanted) or not copy.Save():
            return False
    except (Tf.ErrorException, KeyError, ValueError):  # a field usd-core will not set or
        return False  # clear this way, a spec it will not remove: write the layer anew
    return True


def _spec_paths(layer):
    """The paths of the layer's prim and property specs (targets and connections are
    fields of their property)."""
    paths = []
    layer.Traverse(Sdf.Path.absoluteRootPath, paths.append)
    return {p for p in paths if not (p.IsTargetPath() or p.IsRelationalAttributePath())}


def _has_variants(paths):
    return any(p.ContainsPrimVariantSelection() for p in paths)


def _patch(copy, layer, wanted, present):
    """Make ``copy``'s specs (paths ``present``) and fields those of ``layer`` (``wanted``)."""
    copied = set()
    for path in sorted(wanted, key=lambda p: p.pathElementCount):  # parents first
        if path.GetParentPath() in copied or (path.IsPropertyPath() and path.GetPrimPath() in copied):
            copied.add(path)
            continue
        if path not in present:
            Sdf.CopySpec(layer, path, copy, path)
            copied.add(path)
            continue
        _patch_fields(copy.GetObjectAtPath(path), layer.GetObjectAtPath(path))
    gone = present - wanted
    for path in sorted(gone, key=lambda p: -p.pathElementCount):  # children first
        if path.GetParentPath() in gone or (path.IsPropertyPath() and path.GetPrimPath() in gone):
            continue
        owner = copy.GetObjectAtPath(path.GetParentPath())
        if path.IsPropertyPath():
            owner.RemoveProperty(copy.GetObjectAtPath(path))
        else:
            del owner.nameChildren[path.name]


def _patch_fields(mine, theirs):
    have, want = set(mine.ListInfoKeys()), set(theirs.ListInfoKeys())
    for key in have - want:
        mine.ClearInfo(key)
    for key in theirs.ListInfoKeys():
        value = theirs.GetInfo(key)
        if key not in have or mine.GetInfo(key) != value:
            mine.SetInfo(key, value)


def _same_order(copy, layer, paths):
    """Whether every prim's children come in the same order in both. (Properties may not:
    a flattened layer lists them by name, a copy as they were authored; a stage lists them
    by name either way.)"""
    for path in paths:
        if not path.IsPropertyPath() and (list(copy.GetObjectAtPath(path).nameChildren.keys())
                                          != list(layer.GetObjectAtPath(path).nameChildren.keys())):
            return False
    return True
