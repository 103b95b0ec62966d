"""Reading BVH motion capture, and its forward kinematics, in numpy.

Written for the files found in the wild (``shared/docs/bvh-and-retargeting.md``): the
hierarchy is read line by line (joint names may hold spaces and colons), everything else
as a stream of tokens, so tabs, CRLF, a BOM, blank lines, lowercase keywords, ``Frames:\\t455``
and ``Frame Time:.0083`` all read the same. Channels come in any order and count; the
listed rotation order is the order of intrinsic rotations (CMU's ``Zrotation Yrotation
Xrotation`` is ``R = Rz Ry Rx``). Position channels replace a joint's OFFSET (and on the
root the OFFSET is then ignored). Several ROOTs make a forest whose columns follow file
order. A broken MOTION section gives warnings and the readable part: a partial last frame
is dropped, the real row count wins over ``Frames:``, non-finite values are repaired from
their neighbours in time; only what cannot be read at all is refused.
"""
from __future__ import annotations

import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import BadInputError
from ..skeleton_tree import children_lists, forward_kinematics

#: Frame time assumed when a file has none (CMU's 120 fps).
DEFAULT_FRAME_TIME = 1.0 / 120.0
#: The hierarchy must start within this many bytes, else the file is not BVH.
HEADER_LIMIT = 1 << 20

_CHANNEL = re.compile(r"^([xyz])(position|rotation)$", re.IGNORECASE)


@dataclass(frozen=True)
class Motion:
    """A BVH clip.

    Attributes
    ----------
    names : tuple of str
        Joints in file order (parents before children).
    parents : (k,) int64 ndarray
        -1 for each root.
    offsets : (k, 3) float64 ndarray
        OFFSET of each joint, in the file's units.
    channels : tuple of tuple of str
        Channel names of each joint, normalised (``"Xposition"``, ``"Zrotation"``).
    end_sites : dict of int to (3,) ndarray
        OFFSET of the End Site under a joint.
    values : (f, c) float64 ndarray
        Channel values, frames by columns, all finite.
    frame_time : float
        Seconds per frame.
    warnings : tuple of str
        What was repaired while reading.
    root_positions : str
        ``"absolute"``: a root's position channels are where it is (its OFFSET ignored);
        ``"offset"``: they add to its OFFSET (Rigify's exports).
        :func:`~kinskel_usd.motion.source_clip.source_facts` decides it from the data.
    """

    names: tuple
    parents: np.ndarray
    offsets: np.ndarray
    channels: tuple
    end_sites: dict
    values: np.ndarray
    frame_time: float
    warnings: tuple = field(default_factory=tuple)
    root_positions: str = "absolute"

    @property
    def frames(self):
        return len(self.values)

    @property
    def fps(self):
        """Frames per second; a rate within 0.05 % of a whole number is that number (a
        ``Frame Time`` of 0.008333 is 120 fps, not 120.005)."""
        rate = 1.0 / self.frame_time
        nearest = round(rate)
        return float(nearest) if nearest and abs(rate - nearest) < 5e-4 * rate else rate

    def columns(self, joint):
        """The columns of ``values`` that hold a joint's channels."""
        start = sum(len(c) for c in self.channels[:joint])
        return list(range(start, start + len(self.channels[joint])))


def read_bvh(source, *, fps=None):
    """Read a BVH file.

    Parameters
    ----------
    source : str or Path
        A file path.
    fps : float, optional
        Frames per second to use instead of the file's ``Frame Time`` (some CMU trials were
        captured at 60 fps but say 120).

    Returns
    -------
    Motion

    Raises
    ------
    BadInputError
        Not a BVH file, a hierarchy that cannot be read, or no frame at all.
    """
    path = Path(source)
    try:
        with open(path, "rb") as stream:
            head = stream.read(HEADER_LIMIT)
            if b"HIERARCHY" not in head.upper():  # noise fails here, after 1 MiB at most
                raise BadInputError(f"{path}: not a BVH file (no HIERARCHY in its first "
                                    f"{min(len(head), HEADER_LIMIT)} bytes)")
            data = head + stream.read()
    except OSError as error:
        raise BadInputError(f"{path}: cannot read ({error.strerror})") from None
    text = data.decode("utf-8-sig", errors="replace")
    return parse_bvh(text, name=str(path), fps=fps)


def parse_bvh(text, *, name="bvh", fps=None):
    """Parse BVH text; see :func:`read_bvh`."""
    notes = []
    text = text.lstrip("\ufeff")
    match = re.search(r"^\s*HIERARCHY\b", text, re.IGNORECASE | re.MULTILINE)
    if not match:
        raise BadInputError(f"{name}: not a BVH file (no HIERARCHY)")
    motion_at = re.search(r"^\s*MOTION\b", text[match.end():], re.IGNORECASE | re.MULTILINE)
    header = text[match.end():match.end() + motion_at.start()] if motion_at else text[match.end():]
    names, parents, offsets, channels, end_sites = _hierarchy(header, name)
    if motion_at is None:
        raise BadInputError(f"{name}: no MOTION section")
    body = text[match.end() + motion_at.end():]
    values, frame_time = _motion(body, sum(len(c) for c in channels), name, notes)
    if fps is not None:
        if not fps > 0:
            raise BadInputError(f"{name}: frames per second must be positive, got {fps!r}")
        frame_time = 1.0 / float(fps)
    for note in notes:
        warnings.warn(note, stacklevel=2)
    return Motion(tuple(names), np.array(parents, dtype=np.int64), np.array(offsets, float).reshape(-1, 3),
                  tuple(tuple(c) for c in channels), end_sites, values, frame_time, tuple(notes))


def _hierarchy(header, name):
    names, parents, offsets, channels, end_sites = [], [], [], [], {}
    stack = []  # joint index, or "end" for an End Site
    pending = None
    lines = header.replace("{", "\n{\n").replace("}", "\n}\n").splitlines()
    for number, raw in enumerate(lines, start=1):
        line = raw.strip()
        if not line:
            continue
        words = line.split()
        key = words[0].upper()
        if key in ("ROOT", "JOINT"):
            if key == "JOINT" and not any(isinstance(s, int) for s in stack):
                raise BadInputError(f"{name}: JOINT {' '.join(words[1:])!r} outside a ROOT")
            joint_name = " ".join(words[1:]).strip()
            if not joint_name:
                raise BadInputError(f"{name}: a {key} without a name")
            parent = next((s for s in reversed(stack) if isinstance(s, int)), -1) if key == "JOINT" else -1
            names.append(joint_name)
            parents.append(parent)
            offsets.append([0.0, 0.0, 0.0])
            channels.append([])
            pending = len(names) - 1
        elif key == "END":
            pending = "end"
        elif key == "{":
            if pending is None:
                raise BadInputError(f"{name}: '{{' without a ROOT, JOINT or End Site before it")
            stack.append(pending)
            pending = None
        elif key == "}":
            if not stack:
                raise BadInputError(f"{name}: unbalanced '}}' in the hierarchy")
            stack.pop()
        elif key == "OFFSET":
            try:
                offset = [float(x) for x in words[1:4]]
            except ValueError:
                raise BadInputError(f"{name}: unreadable OFFSET {' '.join(words[1:4])!r}") from None
            if len(offset) != 3 or not all(np.isfinite(offset)) or not stack:
                raise BadInputError(f"{name}: OFFSET needs 3 finite numbers inside a joint")
            if stack[-1] == "end":
                owner = next((s for s in reversed(stack) if isinstance(s, int)), None)
                if owner is not None:
                    end_sites[owner] = np.array(offset)
            else:
                offsets[stack[-1]] = offset
        elif key == "CHANNELS":
            if not stack or stack[-1] == "end":
                raise BadInputError(f"{name}: CHANNELS outside a joint")
            try:
                count = int(words[1])
            except (IndexError, ValueError):
                raise BadInputError(f"{name}: CHANNELS needs a count") from None
            listed = words[2:2 + count]
            if len(listed) != count:
                raise BadInputError(f"{name}: joint {names[stack[-1]]!r} declares {count} channels "
                                    f"but lists {len(listed)}")
            normalised = []
            for channel in listed:
                found = _CHANNEL.match(channel)
                if not found:
                    raise BadInputError(f"{name}: joint {names[stack[-1]]!r} has an unknown channel "
                                        f"{channel!r}")
                normalised.append(found.group(1).upper() + found.group(2).lower())
            channels[stack[-1]] = normalised
        else:
            raise BadInputError(f"{name}: unexpected {words[0]!r} in the hierarchy")
    if not names:
        raise BadInputError(f"{name}: the hierarchy has no joints")
    if stack:
        raise BadInputError(f"{name}: the hierarchy ends inside joint {names[stack[-1]]!r}"
                            if isinstance(stack[-1], int) else f"{name}: the hierarchy is cut short")
    return names, parents, offsets, channels, end_sites


def _motion(body, columns, name, notes):
    tokens = body.split()
    declared, frame_time = None, None
    at = 0
    # "Frames: 455", "Frames:\t455", "Frame Time:.0083", "frame time: 0.0083"
    while at < len(tokens):
        word = tokens[at].lower()
        if word.startswith("frames:"):
            rest = word[len("frames:"):] or (tokens[at + 1] if at + 1 < len(tokens) else "")
            try:
                declared = int(float(rest))
            except ValueError:
                raise BadInputError(f"{name}: unreadable frame count {rest!r}") from None
            at += 1 if word != "frames:" else 2
        elif word == "frame" and at + 1 < len(tokens) and tokens[at + 1].lower().startswith("time:"):
            rest = tokens[at + 1][len("time:"):] or (tokens[at + 2] if at + 2 < len(tokens) else "")
            try:
                frame_time = float(rest)
            except ValueError:
                raise BadInputError(f"{name}: unreadable frame time {rest!r}") from None
            at += 2 if tokens[at + 1].lower() != "time:" else 3
        else:
            break
    numbers = tokens[at:]
    if frame_time is None or not np.isfinite(frame_time) or frame_time <= 0:
        notes.append(f"{name}: no usable Frame Time; assuming {1 / DEFAULT_FRAME_TIME:g} fps")
        frame_time = DEFAULT_FRAME_TIME
    try:
        flat = np.array(numbers, dtype=np.float64)
    except ValueError:
        flat = np.array([_number(t) for t in numbers], dtype=np.float64)
    if columns == 0:
        raise BadInputError(f"{name}: no joint has channels")
    flat, made = _frames_by_line(body, flat, columns, name, notes)
    rows = len(flat) // columns
    if len(flat) % columns:
        notes.append(f"{name}: the last frame is incomplete ({len(flat) % columns} of {columns} "
                     "values); dropped")
    if rows == 0:
        raise BadInputError(f"{name}: the MOTION section has no complete frame")
    if declared is not None and declared != rows:
        notes.append(f"{name}: Frames says {declared} but the file holds {rows}; using {rows}")
    values = flat[:rows * columns].reshape(rows, columns)
    bad = ~np.isfinite(values)
    if bad.sum() > made * columns:  # beyond the frame lines said above
        notes.append(f"{name}: {int(bad.sum()) - made * columns} non-finite value(s) repaired "
                     "from neighbouring frames")
    if bad.any():
        values = _repaired(values, bad)
    return values, frame_time


def _frames_by_line(body, flat, columns, name, notes):
    """The values with a frame line that holds too few or too many (cut short, two run
    together) made a frame of NaNs, repaired from its neighbours below, so that the frames
    after it keep their channels; a cut-off last line is left for the caller to drop. Where
    no line holds one frame (frames wrapped over several lines), the values as they come.
    Returns ``(values, frames made of NaNs)``."""
    lines = body.splitlines()
    start = next((k for k, line in enumerate(lines) if line.strip().lower().startswith("frame time")), None)
    if start is None:
        return flat, 0
    counts = np.array([len(line.split()) for line in lines[start + 1:]])
    lengths = counts[counts > 0]
    if lengths.sum() != len(flat) or not (lengths == columns).any():
        return flat, 0
    cut = lengths[-1] if lengths[-1] < columns else 0  # the file cut off in its last frame
    lengths = lengths[:-1] if cut else lengths
    if (lengths == columns).all():
        return flat, 0
    ends = np.cumsum(lengths)
    odd = np.flatnonzero(lengths != columns)
    notes.append(f"{name}: {len(odd)} frame line(s) do not hold {columns} values (frame "
                 f"{odd[0] + 1} holds {lengths[odd[0]]}); repaired from neighbouring frames")
    frames = [flat[end - n:end] if n == columns else np.full(columns, np.nan)
              for end, n in zip(ends, lengths)]
    return np.concatenate(frames + [flat[len(flat) - cut:]]), len(odd)


def _number(token):
    try:
        return float(token)
    except ValueError:
        return np.nan  # "-1.#IND", "1.#QNAN", garbage: repaired below


def _repaired(values, bad):
    """Fill non-finite values by linear interpolation in time (0 where a column has none)."""
    values = values.copy()
    frames = np.arange(len(values))
    for column in np.flatnonzero(bad.any(axis=0)):
        good = ~bad[:, column]
        values[bad[:, column], column] = (np.interp(frames[bad[:, column]], frames[good],
                                                    values[good, column]) if good.any() else 0.0)
    return values


def local_transforms(motion, frames=None):
    """Joint-local matrices ``(f, k, 4, 4)``: T(offset, or the position channels) . R.

    Parameters
    ----------
    motion : Motion
    frames : slice or index array, optional
    """
    values = motion.values if frames is None else motion.values[frames]
    count = len(values)
    local = np.tile(np.eye(4), (count, len(motion.names), 1, 1))
    for j, channels in enumerate(motion.channels):
        columns = motion.columns(j)
        positioned = any(c.endswith("position") for c in channels)
        # position channels replace the OFFSET; on a root they are absolute (the OFFSET
        # ignored) unless the clip measures them from it
        root = motion.parents[j] < 0
        local[:, j, :3, 3] = (0.0 if positioned and root and motion.root_positions == "absolute"
                              else motion.offsets[j])
        rotation_axes, rotation_columns = [], []
        for channel, column in zip(channels, columns):
            axis = "XYZ".index(channel[0])
            if channel.endswith("position"):
                if root and motion.root_positions == "offset":
                    local[:, j, axis, 3] += values[:, column]
                else:
                    local[:, j, axis, 3] = values[:, column]
            else:
                rotation_axes.append(channel[0])
                rotation_columns.append(column)
        if rotation_axes:
            local[:, j, :3, :3] = Rotation.from_euler(
                "".join(rotation_axes), values[:, rotation_columns], degrees=True).as_matrix()
    return local


def world_transforms(motion, frames=None):
    """Joint-to-world matrices ``(f, k, 4, 4)``."""
    return forward_kinematics(local_transforms(motion, frames), motion.parents)


def format_bvh(motion):
    """BVH text for a :class:`Motion` (tabs, one frame per line, six decimals)."""
    lines = ["HIERARCHY"]
    children = children_lists(motion.parents)

    def joint(j, depth):
        pad = "\t" * depth
        keyword = "ROOT" if motion.parents[j] < 0 else "JOINT"
        lines.append(f"{pad}{keyword} {motion.names[j]}")
        lines.append(pad + "{")
        lines.append(pad + "\tOFFSET " + " ".join(f"{x:.6f}" for x in motion.offsets[j]))
        lines.append(pad + f"\tCHANNELS {len(motion.channels[j])} " + " ".join(motion.channels[j]))
        for c in children[j]:
            joint(c, depth + 1)
        if j in motion.end_sites:
            lines.extend([pad + "\tEnd Site", pad + "\t{",
                          pad + "\t\tOFFSET " + " ".join(f"{x:.6f}" for x in motion.end_sites[j]),
                          pad + "\t}"])
        lines.append(pad + "}")

    for root in np.flatnonzero(motion.parents < 0):
        joint(int(root), 0)
    lines += ["MOTION", f"Frames: {motion.frames}", f"Frame Time: {motion.frame_time:.6f}"]
    lines += [" ".join(f"{v:.6f}" for v in row) for row in motion.values]
    return "\n".join(lines) + "\n"
