"""Writing layers to disk atomically: a temporary file beside the target, then a rename."""
from __future__ import annotations

import os
import struct
import tempfile
from pathlib import Path

from pxr import Sdf, Tf, Usd, UsdGeom

from ..errors import BadInputError, KinskelError
from ..files import replacing
from .layer_patch import save_as_patched_copy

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


def save_layer(layer, path, *, source=None):
    """Export ``layer`` to ``path`` (.usda, .usdc, .usd or .usdz) atomically; a .usdc from a
    usdc ``source`` (the file the layer was made from) as a patched copy of that file (see
    :mod:`~kinskel_usd.usd.layer_patch`)."""
    path = Path(path)
    with replacing(path) as temporary:
        if source is not None and path.suffix.lower() == ".usdc":
            if save_as_patched_copy(layer, source, temporary):
                return
        if path.suffix.lower() == ".usdz":
            # the package's root layer takes the output's name (not the temporary file's),
            # and its entries a fixed time, so the same rig gives the same bytes
            with tempfile.TemporaryDirectory(dir=path.resolve().parent,
                                             prefix=f".{path.name}.") as folder:
                staging = os.path.join(folder, path.stem + ".usdc")
                from pxr import UsdUtils  # only here: it costs 25 ms to import (UsdShade with it)

                # the layer's relative paths (textures, a sublayered input) are relative to
                # the output's folder, not the staging one: anchored there, the package
                # takes the files in
                copy = layer_copy(layer)
                folder_of_output, named = path.resolve().parent, []

                def anchor(asset):
                    named.append(_anchored(asset, folder_of_output))
                    return named[-1]

                UsdUtils.ModifyAssetPaths(copy, anchor)
                missing = [a for a in named if os.path.isabs(a) and not os.path.isfile(a)]
                if missing:
                    raise KinskelError(f"{path}: could not package usdz: {len(missing)} file(s) "
                                       f"it names are missing: {', '.join(missing[:3])}")
                _export(copy, staging)
                try:
                    packed = UsdUtils.CreateNewUsdzPackage(Sdf.AssetPath(staging), temporary)
                except Tf.ErrorException as error:  # a file it names that cannot be read
                    message = " ".join(str(error).split()).rsplit(" : ", 1)[-1].strip("'")
                    raise KinskelError(f"{path}: could not package usdz: {message}") from None
                if not packed:
                    raise KinskelError(f"{path}: could not package usdz")
            fix_zip_times(temporary)
        else:
            _export(layer, temporary)


def _is_relative(asset):
    """Whether an asset path is a file path relative to its layer (not absolute, not a
    resolver's ``scheme:`` path)."""
    return bool(asset) and not os.path.isabs(asset) and ":" not in asset.split("/")[0]


def _anchored(asset, folder):
    return os.path.normpath(os.path.join(folder, asset)) if _is_relative(asset) else asset


#: The time written into every usdz entry: 1980-01-01 00:00, the first a zip can hold.
ZIP_TIME, ZIP_DATE = 0, (0 << 9) | (1 << 5) | 1


def fix_zip_times(filename):
    """Set the modification time of every entry of a zip file (a usdz) to ``ZIP_DATE``,
    in place: in its local headers and in its central directory."""
    with open(filename, "r+b") as stream:
        data = bytearray(stream.read())
        end = data.rfind(b"PK\x05\x06")
        if end < 0:
            raise KinskelError(f"{filename}: not a zip file")
        entries, = struct.unpack_from("<H", data, end + 10)
        directory, = struct.unpack_from("<I", data, end + 16)
        at = directory
        for _ in range(entries):
            if data[at:at + 4] != b"PK\x01\x02":
                raise KinskelError(f"{filename}: damaged zip directory")
            struct.pack_into("<HH", data, at + 12, ZIP_TIME, ZIP_DATE)
            local, = struct.unpack_from("<I", data, at + 42)
            struct.pack_into("<HH", data, local + 10, ZIP_TIME, ZIP_DATE)
            names, extra, comment = struct.unpack_from("<HHH", data, at + 28)
            at += 46 + names + extra + comment
        stream.seek(0)
        stream.write(data)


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
    new opinions are written (see :func:`sublayer_path`)."""
    from .read import open_stage

    source = open_stage(input_path)
    # in memory, tagged with the input's path: messages name the user's file
    root = Sdf.Layer.CreateAnonymous(str(input_path), Sdf.FileFormat.FindById("usda"))
    if not layer:
        # flattening stamps the input's absolute path into the layer's doc: keep the
        # input's own doc instead, so outputs leak no local paths and match in any folder
        root.TransferContent(source.Flatten())
        root.documentation = source.GetRootLayer().documentation
        _reanchor_assets(root, source, Path(output_path).resolve().parent)
        stage = Usd.Stage.Open(root)
        # an input that leaves its units or up axis to USD's fallbacks gets them written
        # down, as they are read (validators and DCCs ask for them)
        if not root.pseudoRoot.HasInfo(UsdGeom.Tokens.metersPerUnit):
            UsdGeom.SetStageMetersPerUnit(stage, UsdGeom.GetStageMetersPerUnit(source))
        if not root.pseudoRoot.HasInfo(UsdGeom.Tokens.upAxis):
            UsdGeom.SetStageUpAxis(stage, UsdGeom.GetStageUpAxis(source))
        return stage
    root.subLayerPaths.append(str(Path(input_path).resolve()))  # relative once saved
    stage = Usd.Stage.Open(root)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.GetStageUpAxis(source))
    UsdGeom.SetStageMetersPerUnit(stage, UsdGeom.GetStageMetersPerUnit(source))
    if source.GetDefaultPrim():
        root.defaultPrim = source.GetDefaultPrim().GetName()
    # a stage reads its frame rate and time range from its root layer only
    for key in ("framesPerSecond", "timeCodesPerSecond", "startTimeCode", "endTimeCode"):
        if source.GetRootLayer().pseudoRoot.HasInfo(key):
            root.pseudoRoot.SetInfo(key, source.GetRootLayer().pseudoRoot.GetInfo(key))
    return stage


def _reanchor_assets(flat, source, folder):
    """Asset paths the input gave relative to its layers (``./tex/skin.png``), which
    flattening made absolute, made relative to the output's ``folder`` again, so that the
    output names no local path and moves with its files; absolute and resolver paths stay
    as they were authored."""
    def relative(authored):
        return _is_relative(authored.path if hasattr(authored, "path") else str(authored))

    def moved(value):
        if os.path.isabs(value.path):
            return Sdf.AssetPath(os.path.relpath(value.path, folder).replace(os.sep, "/"))
        return value

    def visit(path):
        if not path.IsPropertyPath():
            return
        spec = flat.GetAttributeAtPath(path)
        if spec is None or spec.typeName not in (Sdf.ValueTypeNames.Asset, Sdf.ValueTypeNames.AssetArray):
            return
        attribute = source.GetAttributeAtPath(path)
        stack = attribute.GetPropertyStack(Usd.TimeCode.Default()) if attribute else []
        authored = next((s.default for s in stack if s.HasDefaultValue()), None)
        if authored is None or not spec.HasDefaultValue():
            return
        if spec.typeName == Sdf.ValueTypeNames.Asset and relative(authored):
            spec.default = moved(spec.default)
        elif spec.typeName == Sdf.ValueTypeNames.AssetArray and len(authored) == len(spec.default):
            spec.default = Sdf.AssetPathArray([moved(a) if relative(given) else a
                                               for given, a in zip(authored, spec.default)])

    flat.Traverse(Sdf.Path.absoluteRootPath, visit)


def sublayer_path(input_path, output_path):
    """A ``layer`` output's path to its input, relative to where the output is written."""
    return os.path.relpath(Path(input_path).resolve(), Path(output_path).resolve().parent)


def output_stage(input_path, output_path, *, inputs=None, overwrite=False, layer=False):
    """The checked output path's stage to author on (see :func:`stage_to_write`); ``inputs``
    (default the input) are the files the output must not replace."""
    check_output_path(output_path, inputs=inputs or [input_path], overwrite=overwrite)
    return stage_to_write(input_path, output_path, layer)


#: The key of the inputs' digest in an output's customLayerData.
DIGEST_KEY = "kinskel:inputs"


def save_output(stage, input_path, output_path, layer=False, digest=None):
    """Write the stage's root layer to ``output_path`` atomically, a ``layer`` output's
    sublayer path made relative to it, the ``digest`` of its inputs (see
    :func:`kinskel_usd.files.inputs_digest`) in its customLayerData."""
    root = stage.GetRootLayer()
    if layer:  # edited apart from the open stage, which would try to load the new path
        root = layer_copy(root)  # from where it is and warn (a layer is small to copy)
        root.subLayerPaths[0] = sublayer_path(input_path, output_path)
    if digest:
        data = dict(root.customLayerData)
        data[DIGEST_KEY] = digest
        root.customLayerData = data
    save_layer(root, output_path, source=None if layer else input_path)


def recorded_digest(path):
    """The inputs' digest an output recorded, or None (no file, or none recorded)."""
    import re

    path = Path(path)
    if not path.is_file():
        return None
    if path.suffix.lower() == ".usda":  # the layer's metadata comes first: read only that
        with open(path, "rb") as stream:
            head = stream.read(1 << 16).decode("utf-8", errors="replace")
        found = re.search(r'"%s"\s*=\s*"([0-9a-f]{64})"' % re.escape(DIGEST_KEY), head)
        return found.group(1) if found else None
    try:
        layer = Sdf.Layer.OpenAsAnonymous(str(path))
    except Tf.ErrorException:
        return None
    return (layer.customLayerData or {}).get(DIGEST_KEY) if layer else None


def layer_copy(layer):
    """An anonymous copy of a layer's content (edit it without recomposing a stage)."""
    copy = Sdf.Layer.CreateAnonymous(".usda")
    copy.TransferContent(layer)
    return copy


def copy_as(input_path, output_path):
    """Write a USD file again in another format (``.usda`` -> ``.usdz``)."""
    from .read import open_stage

    save_layer(open_stage(input_path).GetRootLayer(), output_path)


def new_stage():
    """An empty stage in memory, for building an asset."""
    return Usd.Stage.CreateInMemory()
