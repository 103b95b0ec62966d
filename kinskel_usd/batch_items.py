"""The items of ``kinskel batch``: a library of characters rigged, and every motion put on
every one of them (run by :mod:`kinskel_usd.batch_run` on this machine's cores or a Dask
cluster).

A manifest (JSON or TOML) lists ``characters`` (USD assets, or meshes with a markers file,
as paths or globs relative to the manifest), optionally ``motions`` (BVH) and ``options``
(``{"rig": {...}, "retarget": {...}}``). Each character is rigged to
``OUTDIR/<character>/rigged.usda``, each motion retargeted onto it to
``OUTDIR/<character>/<motion>.usda`` after its rig. Items carry paths, not arrays, so any
worker that sees the same files can run them.

Every output records the digest of its inputs (see :func:`kinskel_usd.files.inputs_digest`):
an item whose output already holds the digest it would write is skipped, so a rerun redoes
only what changed or never finished. An item whose worker died is run again, up to
``retries`` times; a bad input is reported, not retried; one failure never stops the rest.
"""
from __future__ import annotations

import glob
import json
import time
import warnings
from pathlib import Path

from .errors import BadInputError, KinskelError
from .mesh_files import MESH_SUFFIXES

RIG_OPTIONS = ("weights", "max_influences", "propose", "front", "spine")
RETARGET_OPTIONS = ("fps", "in_place", "foot_fix", "source_up", "source_units", "force")
#: Where item attempts are counted (beside the outputs, seen by every worker).
ATTEMPTS = ".kinskel-batch"


def read_manifest(path):
    """The manifest as items, in dependency order: ``[{"id", "kind", ...}]``.

    Raises
    ------
    BadInputError
        A manifest that cannot be read, or that names nothing.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as error:
        raise BadInputError(f"{path}: cannot read the manifest ({error.strerror})") from None
    try:
        if path.suffix.lower() == ".toml":
            import tomllib

            data = tomllib.loads(text)
        else:
            data = json.loads(text)
    except ImportError:
        raise BadInputError(f"{path}: a TOML manifest needs Python 3.11 (use JSON)") from None
    except ValueError as error:
        raise BadInputError(f"{path}: not a manifest ({error})") from None
    if not isinstance(data, dict) or not isinstance(data.get("characters"), list):
        raise BadInputError(f'{path}: expected {{"characters": [...], "motions": [...]}}')
    options = data.get("options") or {}
    unknown = set(options) - {"rig", "retarget"} | set(options.get("rig", {})) - set(RIG_OPTIONS) \
        | set(options.get("retarget", {})) - set(RETARGET_OPTIONS)
    if unknown:
        raise BadInputError(f"{path}: unknown option(s) {', '.join(sorted(unknown))}")
    characters = [c for entry in data["characters"] for c in _expand(path.parent, entry)]
    motions = [m["path"] for entry in data.get("motions") or [] for m in _expand(path.parent, entry)]
    if not characters:
        raise BadInputError(f"{path}: no character file matches {data['characters']}")
    return characters, motions, options


def _expand(folder, entry):
    if isinstance(entry, str):
        entry = {"path": entry}
    if not isinstance(entry, dict) or not isinstance(entry.get("path"), str):
        raise BadInputError(f"manifest: an entry must be a path or {{\"path\": ...}}, got {entry!r}")
    matches = sorted(glob.glob(str(folder / entry["path"]))) if any(
        c in entry["path"] for c in "*?[") else [str(folder / entry["path"])]
    out = []
    for match in matches:
        item = dict(entry, path=str(Path(match).resolve()))
        if entry.get("markers"):
            item["markers"] = str((folder / entry["markers"]).resolve())
        out.append(item)
    return out


def plan(manifest, outdir):
    """The items of a manifest, rigs before the retargets that need them."""
    characters, motions, options = read_manifest(manifest)
    outdir = Path(outdir).resolve()
    items, names = [], set()
    for character in characters:
        name = Path(character["path"]).stem
        while name in names:
            name += "_"
        names.add(name)
        rigged = outdir / name / "rigged.usda"
        items.append({"id": f"{name}/rigged", "kind": "rig", "input": character["path"],
                      "markers": character.get("markers"), "units": character.get("units"),
                      "up": character.get("up"), "output": str(rigged),
                      "options": options.get("rig", {})})
        for motion in motions:
            items.append({"id": f"{name}/{Path(motion).stem}", "kind": "retarget",
                          "input": str(rigged), "motion": motion, "after": f"{name}/rigged",
                          "output": str(outdir / name / f"{Path(motion).stem}.usda"),
                          "options": options.get("retarget", {})})
    return items


def run_item(item, force=False, after=None, retries=None):
    """Run one item (in a worker): ``{"id", "status", "output", "seconds", "warnings",
    "reason"?}``, status ``done``, ``skipped`` or ``failed``. With ``retries``, an item that
    workers have started more than ``retries + 1`` times (its earlier workers died: counted
    on disk, beside the outputs) fails without running, whoever sent it again."""
    started = time.perf_counter()
    report = {"id": item["id"], "kind": item["kind"], "output": item["output"], "warnings": []}
    _count_attempt(item)
    if retries is not None and attempts(item) > retries + 1:
        return {**report, "status": "failed", "seconds": 0.0,
                "reason": f"its worker died {times(attempts(item) - 1)}"}
    if after is not None and after["status"] == "failed":
        return {**report, "status": "failed", "seconds": 0.0,
                "reason": f"its character's rig failed: {after.get('reason', '')}"}
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            status = _rig(item, force) if item["kind"] == "rig" else _retarget(item, force)
        report.update(status=status, warnings=[str(w.message) for w in caught])
    except KinskelError as error:
        report.update(status="failed", reason=" ".join(str(error).split()))
    except Exception as error:  # noqa: BLE001 - a bug is this item's failure, not the batch's
        report.update(status="failed", reason=f"internal error: {type(error).__name__}: {error}")
    report["seconds"] = round(time.perf_counter() - started, 3)
    return report


def _rig(item, force):
    from .api import import_mesh, rig_file

    output = Path(item["output"])
    output.parent.mkdir(parents=True, exist_ok=True)
    source, markers = item["input"], item.get("markers")
    if Path(source).suffix.lower() in MESH_SUFFIXES:  # a mesh file: made a USD asset first
        asset = output.with_name("asset.usda")
        import_mesh(source, asset, markers=markers, up_axis=item.get("up") or "Y",
                    meters_per_unit=item.get("units") or 1.0, overwrite=True)
        source, markers = str(asset), None
    if not force and up_to_date(item, source):
        return "skipped"
    rig_file(source, output, markers=markers, options=_rig_options(item), overwrite=True)
    return "done"


def _rig_options(item):
    from .options import RigOptions, axis_vector

    settings = dict(item["options"])
    if isinstance(settings.get("front"), str):
        settings["front"] = axis_vector(settings["front"])
    return RigOptions(**settings)


def _retarget_options(item):
    from .options import axis_vector

    options = {"fps": None, "in_place": False, "foot_fix": True, "source_up": None,
               "source_units": None, "force": False, **item["options"]}
    if isinstance(options["source_up"], str):
        options["source_up"] = axis_vector(options["source_up"])
    return options


def expected_digest(item, source=None):
    """The digest the item's output will record: what :func:`kinskel_usd.rig_file` and
    :func:`kinskel_usd.retarget_file` compute for the same inputs."""
    if item["kind"] == "rig":
        from .api import rig_digest

        markers = None if source and source != item["input"] else item.get("markers")
        return rig_digest(source or item["input"], markers, _rig_options(item))
    from .animation import retarget_digest

    return retarget_digest(item["input"], item["motion"], **_retarget_options(item))


def up_to_date(item, source=None):
    """Whether the item's output already records the digest it would write."""
    if not Path(item["output"]).is_file():
        return False  # nothing to read (and USD not even imported: a fresh batch starts at once)
    from .usd.output import recorded_digest

    if item["kind"] == "rig" and source is None and Path(item["input"]).suffix.lower() in MESH_SUFFIXES:
        return False  # known only once the mesh is imported, in the worker
    if item["kind"] == "retarget" and not Path(item["input"]).is_file():
        return False
    return recorded_digest(item["output"]) == expected_digest(item, source)


def _retarget(item, force):
    from .animation import retarget_file

    if not force and up_to_date(item):
        return "skipped"
    retarget_file(item["input"], item["motion"], item["output"], overwrite=True,
                  **_retarget_options(item))
    return "done"


def attempts_file(item):
    """Where the times a worker started the item are counted (one byte each)."""
    return Path(item["output"]).parent.parent / ATTEMPTS / (item["id"].replace("/", "__") + ".attempts")


def _count_attempt(item):
    file = attempts_file(item)
    file.parent.mkdir(parents=True, exist_ok=True)
    with open(file, "a") as stream:
        stream.write("x")


def times(count):
    """``"once"``, ``"2 times"`` …"""
    return "once" if count == 1 else f"{count} times"


def attempts(item):
    """How many times a worker started the item."""
    file = attempts_file(item)
    return len(file.read_text()) if file.is_file() else 0


def commands(items):
    """One plain ``kinskel`` command per item, in dependency order (for a farm queue)."""
    import shlex

    lines = []
    for item in items:
        if item["kind"] == "rig":
            words = ["kinskel", "rig", item["input"], "-o", item["output"]]
            if item.get("markers"):
                words += ["--markers", item["markers"]]
            for key, value in item["options"].items():
                words += [f"--{key.replace('_', '-')}", str(value)] if key != "front" else []
        else:
            words = ["kinskel", "retarget", item["input"], item["motion"], "-o", item["output"]]
            for key, value in item["options"].items():
                if key == "foot_fix":
                    words += [] if value else ["--no-foot-fix"]
                elif isinstance(value, bool):
                    words += [f"--{key.replace('_', '-')}"] if value else []
                elif value is not None:
                    words += [f"--{key.replace('_', '-')}", str(value)]
        lines.append(" ".join(shlex.quote(w) for w in words))
    return lines
