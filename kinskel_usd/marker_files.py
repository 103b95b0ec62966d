"""Reading joint markers from JSON: ``{"JointName": [x, y, z], ...}``."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .errors import BadInputError
from .model import Markers


def read_markers_json(path):
    """Read a markers file.

    Parameters
    ----------
    path : str or Path
        A JSON object mapping joint names to ``[x, y, z]``.

    Returns
    -------
    Markers

    Raises
    ------
    BadInputError
        If the file is missing, not JSON, or not of that shape.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as error:
        raise BadInputError(f"{path}: cannot read markers ({error.strerror})") from None
    except UnicodeDecodeError as error:
        raise BadInputError(f"{path}: not a markers file (not UTF-8 text at byte {error.start})") from None
    def unique_keys(pairs):
        seen = {}
        for key, value in pairs:
            if key in seen:
                raise BadInputError(f"{path}: marker {key!r} is given twice")
            seen[key] = value
        return seen

    try:
        data = json.loads(text, object_pairs_hook=unique_keys)
    except json.JSONDecodeError as error:
        raise BadInputError(f"{path}: not JSON ({error.msg} at line {error.lineno})") from None
    except RecursionError:
        raise BadInputError(f"{path}: not a markers file (nested too deeply)") from None
    return markers_from_mapping(data, source=str(path))


def markers_from_mapping(data, *, source="markers"):
    """Markers from ``{"JointName": [x, y, z], ...}``, checked."""
    if not isinstance(data, dict):
        raise BadInputError(f"{source}: expected an object {{\"JointName\": [x, y, z], ...}}, "
                            f"got {type(data).__name__}")
    names, positions = [], []
    for name, value in data.items():
        if not isinstance(name, str):
            raise BadInputError(f"{source}: marker names must be strings, got {name!r}")
        ok = isinstance(value, (list, tuple, np.ndarray)) and len(value) == 3 and all(
            isinstance(x, (int, float, np.number)) and not isinstance(x, (bool, np.bool_))
            for x in value)
        if not ok:
            raise BadInputError(f"{source}: marker {name!r} must be [x, y, z] numbers, got {value!r}")
        if not all(math.isfinite(x) for x in value):
            raise BadInputError(f"{source}: marker {name!r} is not finite: {value!r}")
        names.append(name)
        positions.append([float(x) for x in value])
    return Markers(tuple(names), np.array(positions).reshape(-1, 3))
