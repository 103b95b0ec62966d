"""Small meshes built in code for closed-form tests."""
import numpy as np


def capped_cylinder(radius=1.0, length=10.0, rings=40, segments=24):
    """A closed cylinder along +Y (from y=0 to y=length), with flat caps, as triangles."""
    angles = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    ys = np.linspace(0, length, rings)
    ring = np.stack([radius * np.cos(angles), np.zeros(segments), radius * np.sin(angles)], 1)
    points = [ring + [0, y, 0] for y in ys]
    points = np.concatenate(points + [[[0, 0, 0]], [[0, length, 0]]])
    bottom, top = len(points) - 2, len(points) - 1
    triangles = []
    for r in range(rings - 1):
        for s in range(segments):
            a, b = r * segments + s, r * segments + (s + 1) % segments
            c, d = a + segments, b + segments
            triangles += [[a, c, b], [b, c, d]]
    for s in range(segments):
        a, b = s, (s + 1) % segments
        triangles.append([bottom, a, b])
        a, b = (rings - 1) * segments + s, (rings - 1) * segments + (s + 1) % segments
        triangles.append([top, b, a])
    return np.asarray(points, float), np.asarray(triangles, np.int64)


def bent_tube(radius=0.5, length=6.0, angle=60.0, **kwargs):
    """A capped cylinder bent at its middle by ``angle`` degrees (about +Z), like a limb
    with an elbow. Returns (points, triangles, elbow)."""
    points, triangles = capped_cylinder(radius, length, **kwargs)
    half = length / 2
    bent = points.copy()
    upper = points[:, 1] > half
    theta = np.radians(angle)
    rot = np.array([[np.cos(theta), -np.sin(theta), 0], [np.sin(theta), np.cos(theta), 0], [0, 0, 1]])
    bent[upper] = (points[upper] - [0, half, 0]) @ rot.T + [0, half, 0]
    return bent, triangles, np.array([0.0, half, 0.0])
