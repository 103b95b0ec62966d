"""A "scan" made from a shared MakeHuman body: finer, noisy, with holes, a hair cap, a floor
disc and loose bits, the defects body scans bring."""
import numpy as np

from realdata import body


def subdivided(points, triangles, levels):
    """Every triangle split into four ``levels`` times, each time lightly smoothed."""
    import trimesh

    mesh = trimesh.Trimesh(points, triangles, process=False)
    for _ in range(levels):
        vertices, faces = trimesh.remesh.subdivide(mesh.vertices, mesh.faces)
        mesh = trimesh.Trimesh(vertices, faces, process=False)
        trimesh.smoothing.filter_taubin(mesh, iterations=1)
    return np.asarray(mesh.vertices), np.asarray(mesh.faces)


def scanned(name="mh_base_neutral", levels=2, seed=7):
    """``(clean points, clean triangles, scan points, scan triangles, truth)``.

    The scan is the clean body (``levels`` subdivisions) with noise of 0.1 % of the height
    along the normals, holes cut at both armpits and soles, a separate open hair cap over
    the crown, a floor disc under the feet, a few loose bits and duplicated points.
    """
    import trimesh

    points, triangles, truth, _ = body(name)
    clean, faces = subdivided(points, triangles, levels)
    height = np.ptp(clean[:, 1])
    rng = np.random.default_rng(seed)
    normals = trimesh.Trimesh(clean, faces, process=False).vertex_normals
    noisy = clean + normals * rng.normal(0.0, 0.001 * height, (len(clean), 1))
    centres = noisy[faces].mean(axis=1)
    holes = []
    for side in ("Left", "Right"):
        shoulder, foot = truth[f"{side}Arm"], truth[f"{side}Foot"]
        holes.append(shoulder - [0.0, 0.06 * height, 0.0])  # the armpit, under the shoulder
        sole = noisy[np.argmin(np.linalg.norm((noisy - foot)[:, [0, 2]], axis=1)
                               + 10 * (noisy[:, 1] - noisy[:, 1].min()))]
        holes.append(sole)
    cut = np.zeros(len(faces), dtype=bool)
    for centre in holes:
        cut |= np.linalg.norm(centres - centre, axis=1) < 0.02 * height
    kept = faces[~cut]
    parts = [(noisy, kept)]
    # a hair cap: the skin above the brow, lifted by 1 % of the height, as its own open shell
    crown = noisy[:, 1] > truth["Head"][1] + 0.04 * height
    cap = kept[crown[kept].all(axis=1)]
    used = np.unique(cap)
    index = np.full(len(noisy), -1)
    index[used] = np.arange(len(used))
    parts.append((noisy[used] + normals[used] * 0.01 * height, index[cap]))
    # a floor disc under the feet, and three loose bits floating beside the body
    angles = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    middle = noisy.mean(axis=0)
    floor = np.vstack([[middle[0], noisy[:, 1].min() - 0.002 * height, middle[2]],
                       np.column_stack([middle[0] + 0.4 * height * np.cos(angles),
                                        np.full(48, noisy[:, 1].min() - 0.002 * height),
                                        middle[2] + 0.4 * height * np.sin(angles)])])
    parts.append((floor, np.array([[0, 1 + (k + 1) % 48, 1 + k] for k in range(48)])))
    bit = trimesh.creation.icosphere(subdivisions=1, radius=0.005 * height)
    for offset in ([0.3, 0.5, 0.1], [-0.3, 0.9, 0.0], [0.2, 0.2, -0.2]):
        parts.append((np.asarray(bit.vertices) + middle + np.multiply(offset, height),
                      np.asarray(bit.faces)))
    all_points, all_faces, start = [], [], 0
    for p, f in parts:
        all_points.append(p)
        all_faces.append(f + start)
        start += len(p)
    scan_points = np.vstack(all_points)
    scan_faces = np.vstack(all_faces)
    # duplicated points: some triangles use a copy of their first corner
    copies = rng.choice(len(scan_faces), 50, replace=False)
    extra = scan_points[scan_faces[copies, 0]]
    scan_faces[copies, 0] = len(scan_points) + np.arange(50)
    return clean, faces, np.vstack([scan_points, extra]), scan_faces, truth
