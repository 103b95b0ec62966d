"""Writing layers to disk atomically: a temporary file beside the target, then a rename."""
from __future__ import annotations

import os
from pathlib import Path

from pxr import Sdf, Tf, Usd, UsdGeom, UsdUtils

from ..errors import BadInputError, KinskelError
from ..files import replacing

SUFFIXES = (".usda", ".usdc", ".usd", ".usdz")


def check_output_path(path, *, inputs=(), overwrite=False):
    """Refuse an output path that cannot be written, or that would replace an input."""
    path = Path(path)
    if path.suffix.lower() not in SUFFIXES:
        raise BadInputError(f"{path}: output must end in one of {', '.join(SUFFIXES)}")
    folder = path.resolve().parent
    if not folder.is_dir():
        raise BadInputError(f"{path}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise BadInputError(f"{path}: folder {folder} is not writable")
    for source in inputs:
        if Path(source).resolve() == path.resolve() and not overwrite:
            raise BadInputError(f"{path}: output is the input file; choose another path "
                                "(or pass --overwrite)")
    return path


def save_layer(layer, path):
    """Export ``layer`` to ``path`` (.usda, .usdc, .usd or .usdz) atomically."""
    path = Path(path)
    with replacing(path) as temporary:
        if path.suffix.lower() == ".usdz":
            staging = temporary[:-5] + ".usdc"
            try:
                _export(layer, staging)
                if not UsdUtils.CreateNewUsdzPackage(Sdf.AssetPath(staging), temporary):
                    raise KinskelError(f"{path}: could not package usdz")
            finally:
                if os.path.exists(staging):
                    os.remove(staging)
        else:
            _export(layer, temporary)


def _export(layer, filename):
    try:
        ok = layer.Export(filename)
    except Tf.ErrorException as error:
        raise KinskelError(f"{filename}: could not write ({error})") from None
    if not ok:
        raise KinskelError(f"{filename}: could not write")


def stage_to_write(input_path, output_path, layer=False):
    """A stage whose root layer becomes the output: the input flattened (everything it
    composes to), or with ``layer`` a new layer that sublayers the input, so that only the
    new opinions are written (see :func:`point_sublayer`)."""
    from .read import open_stage

    source = open_stage(input_path)
    if not layer:
        return Usd.Stage.Open(source.Flatten())
    root = Sdf.Layer.CreateAnonymous(Path(output_path).suffix)
    root.subLayerPaths.append(str(Path(input_path).resolve()))  # relative once saved
    stage = Usd.Stage.Open(root)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.GetStageUpAxis(source))
    UsdGeom.SetStageMetersPerUnit(stage, UsdGeom.GetStageMetersPerUnit(source))
    if source.GetDefaultPrim():
        root.defaultPrim = source.GetDefaultPrim().GetName()
    return stage


def point_sublayer(stage, input_path, output_path, layer=False):
    """Make a ``layer`` output's sublayer path relative to where the output is written."""
    if layer:
        stage.GetRootLayer().subLayerPaths[0] = os.path.relpath(
            Path(input_path).resolve(), Path(output_path).resolve().parent)


def copy_as(input_path, output_path):
    """Write a USD file again in another format (``.usda`` -> ``.usdz``)."""
    from .read import open_stage

    save_layer(open_stage(input_path).GetRootLayer(), output_path)


def new_stage():
    """An empty stage in memory, for building an asset."""
    return Usd.Stage.CreateInMemory()
