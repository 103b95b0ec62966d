"""Small BVH files written in code, and an independent forward kinematics to check against."""
import numpy as np

AXIS_MATRIX = {
    "X": lambda a: np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]]),
    "Y": lambda a: np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]]),
    "Z": lambda a: np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]]),
}

#: (name, parent, offset, channels); an arm with a position channel on a child
JOINTS = [
    ("Hips", None, (0.5, 1.0, -0.2), "Xposition Yposition Zposition {r}"),
    ("Spine", "Hips", (0.0, 2.0, 0.1), "{r}"),
    ("Head", "Spine", (0.0, 1.5, 0.3), "{r}"),
    ("Arm", "Spine", (1.2, 0.4, 0.0), "{r}"),
    ("Hand", "Arm", (2.0, -0.5, 0.2), "Yposition {r}"),
]


def bvh_text(order="ZYX", frames=5, seed=0, joints=JOINTS, frame_time="0.0333333"):
    """A BVH file with rotation channels in ``order`` and random motion."""
    rng = np.random.default_rng(seed)
    rotation = " ".join(f"{axis}rotation" for axis in order)
    lines, depth = ["HIERARCHY"], 0
    children = {}
    for name, parent, offset, channels in joints:
        children.setdefault(parent, []).append((name, offset, channels.format(r=rotation)))

    def write(name, offset, channels, level, root):
        pad = "\t" * level
        lines.append(f"{pad}{'ROOT' if root else 'JOINT'} {name}")
        lines.append(pad + "{")
        lines.append(f"{pad}\tOFFSET {offset[0]} {offset[1]} {offset[2]}")
        lines.append(f"{pad}\tCHANNELS {len(channels.split())} {channels}")
        kids = children.get(name, [])
        for kid in kids:
            write(*kid, level + 1, False)
        if not kids:
            lines.extend([pad + "\tEnd Site", pad + "\t{", pad + "\t\tOFFSET 0 0.5 0", pad + "\t}"])
        lines.append(pad + "}")

    for root in children[None]:
        write(*root, depth, True)
    columns = sum(len(c.format(r=rotation).split()) for _, _, _, c in joints)
    values = rng.uniform(-90, 90, size=(frames, columns))
    lines += ["MOTION", f"Frames: {frames}", f"Frame Time: {frame_time}"]
    lines += [" ".join(f"{v:.6f}" for v in row) for row in values]
    return "\n".join(lines) + "\n", np.round(values, 6)


def reference_positions(values, order="ZYX", joints=JOINTS):
    """World positions ``(f, k, 3)`` by a plain loop over frames and joints: each joint's
    matrix is T(offset, with its position channels in place) times the product of its
    rotation channels in listed order."""
    names = [j[0] for j in joints]
    out = np.zeros((len(values), len(joints), 3))
    rotation = [f"{axis}rotation" for axis in order]
    for f, row in enumerate(values):
        world = {}
        column = 0
        for name, parent, offset, channels in joints:
            listed = channels.format(r=" ".join(rotation)).split()
            translation = np.array(offset, float)
            if parent is None and any(c.endswith("position") for c in listed):
                translation = np.zeros(3)
            turn = np.eye(3)
            for channel in listed:
                value = row[column]
                column += 1
                if channel.endswith("position"):
                    translation["XYZ".index(channel[0])] = value
                else:
                    turn = turn @ AXIS_MATRIX[channel[0]](np.radians(value))
            matrix = np.eye(4)
            matrix[:3, :3], matrix[:3, 3] = turn, translation
            world[name] = world[parent] @ matrix if parent else matrix
            out[f, names.index(name)] = world[name][:3, 3]
    return out
