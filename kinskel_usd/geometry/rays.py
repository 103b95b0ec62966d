"""Rays against triangle surfaces.

Own code rather than trimesh's ray queries: those need the optional ``rtree`` package (or
Embree) for their triangle tree, which is not a dependency; this caster tests only the
triangles whose bounding sphere the line passes (1.2 ms a ray on the 13k-vertex MakeHuman
body, 2026-12-16) and merges the hits a shared edge or vertex gives twice: into one
crossing where the triangles there face the same way, into none where they face opposite
ways (the ray grazes a fold's edge, as it does on a noisy scan).
"""
from __future__ import annotations

import numpy as np

#: Crossings closer than this (in the ray's units) are one place: a ray through a shared
#: edge or vertex meets every triangle there at the same distance.
SAME_CROSSING = 1e-9
#: Rays tested together are taken in groups of at most this many ray-triangle pairs.
RAY_TESTS = 2_000_000


def _merged(distances, entering):
    """Sorted crossings with those at one place merged: as many entries as exits there
    cancel out (a ray touching a silhouette edge or vertex of a fold goes neither in nor
    out; counted as an exit then an entry, it had closed a stretch inside and opened one
    that never closed), otherwise one crossing of the way most of them go."""
    if len(distances) < 2:
        return distances, entering
    place = np.concatenate([[0], np.cumsum(np.diff(distances) >= SAME_CROSSING)])
    net = np.bincount(place, np.where(entering, 1.0, -1.0))
    first = np.concatenate([[0], np.flatnonzero(np.diff(place)) + 1])
    kept = net != 0
    return distances[first[kept]], net[kept] > 0


class RayCaster:
    """Rays against one triangle surface, with its per-triangle data computed once.

    Parameters
    ----------
    vertices : (v, 3) float64 ndarray
    triangles : (t, 3) int64 ndarray
        Oriented with normals ``(b - a) x (c - a)`` pointing out of the body.
    """

    def __init__(self, vertices, triangles):
        corners = np.asarray(vertices, dtype=np.float64)[np.asarray(triangles)]
        self.v0 = corners[:, 0]
        self.e1 = corners[:, 1] - self.v0
        self.e2 = corners[:, 2] - self.v0
        self.centres = corners.mean(axis=1)
        self.radii = np.linalg.norm(corners - self.centres[:, None], axis=2).max(axis=1)
        # how near the line must pass a centre, squared, with room for rounding
        self.reach_squared = (self.radii * (1 + 1e-6) + 1e-9 * (1 + np.abs(self.centres).max())) ** 2
        # centres about their own middle, by coordinate, for the squared distances of
        # crossings' first test as dot products (three times faster than the offsets'
        # norms on 27k triangles)
        self._middle = self.centres.mean(axis=0) if len(self.centres) else np.zeros(3)
        self._relative = np.ascontiguousarray((self.centres - self._middle).T)
        self._relative_squared = np.einsum("ij,ij->j", self._relative, self._relative)
        self._size_squared = float(self._relative_squared.max(initial=0.0))

    def crossings(self, origin, direction):
        """Where a ray crosses the surface (Moeller-Trumbore), and whether it enters there.

        Parameters
        ----------
        origin, direction : (3,) float64 ndarray
            ``direction`` need not be unit length; distances are in its units.

        Returns
        -------
        distances : (h,) float64 ndarray
            Ray parameters ``t > 0`` of the crossings, ascending, hits on shared edges and
            vertices merged.
        entering : (h,) bool ndarray
            Whether the ray goes into the body there (against the triangle's normal).
        """
        _, t, entering = self._hits(np.asarray(origin, dtype=np.float64)[None],
                                    np.asarray(direction, dtype=np.float64), False)
        order = np.argsort(t)
        distances, entering = t[order], entering[order]
        return _merged(distances, entering)

    def crossings_from(self, origins, direction, *, line=False):
        """:meth:`crossings` of the rays from each of ``origins`` (k, 3) along one
        ``direction``, tested together (the neck's sections, the ground under an arm);
        with ``line``, of the whole lines through them (``t < 0`` too, ``t = 0`` not).
        Returns a list of ``(distances, entering)``, one per origin."""
        origins = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
        direction = np.asarray(direction, dtype=np.float64)
        chunk = max(1, RAY_TESTS // max(len(self.centres), 1))
        found = [None] * len(origins)
        for first in range(0, len(origins), chunk):
            rays = np.arange(first, min(first + chunk, len(origins)))
            ray, t, entering = self._hits(origins[rays], direction, line)
            ray = rays[ray]
            order = np.lexsort((t, ray))
            ray, t, entering = ray[order], t[order], entering[order]
            ends = np.searchsorted(ray, rays, side="right")
            starts = np.searchsorted(ray, rays, side="left")
            for k, start, end in zip(rays, starts, ends):
                found[k] = _merged(t[start:end], entering[start:end])
        return found

    def _hits(self, origins, direction, line, eps=1e-14):
        """``(ray, t, entering)`` of every crossing of the rays from ``origins``, unsorted."""
        unit = direction / np.linalg.norm(direction)
        # only triangles whose bounding sphere the ray's line passes through: the squared
        # distance of each centre c from the line, |c - o|^2 - ((c - o) . u)^2, expanded;
        # its rounding (a few ulps of the squared sizes) is allowed for
        start = origins - self._middle
        beyond = start @ unit
        along = (unit @ self._relative)[None, :] - beyond[:, None]
        across_squared = (self._relative_squared[None, :] - 2.0 * (start @ self._relative)
                          + np.einsum("ij,ij->i", start, start)[:, None] - along * along)
        slack = 1e-12 * (self._size_squared + np.einsum("ij,ij->i", start, start))
        ray, near = np.nonzero(across_squared <= self.reach_squared[None, :] + slack[:, None])
        v0, e1, e2 = self.v0[near], self.e1[near], self.e2[near]
        p = np.cross(direction, e2)
        det = np.einsum("ij,ij->i", e1, p)
        ok = np.abs(det) > eps
        inv = np.zeros_like(det)
        inv[ok] = 1.0 / det[ok]
        s = origins[ray] - v0
        u = np.einsum("ij,ij->i", s, p) * inv
        q = np.cross(s, e1)
        v = (q @ direction) * inv
        t = np.einsum("ij,ij->i", e2, q) * inv
        tol = 1e-12
        hit = ok & (u >= -tol) & (v >= -tol) & (u + v <= 1 + tol) & ((t != 0) if line else (t > 0))
        return ray[hit], t[hit], det[hit] > 0

    def encloses(self, point):
        """Whether the surface encloses ``point``: odd crossings on two of the three rays
        along the axes from it (a surface with a hole or a seam still answers)."""
        return sum(len(self.crossings(point, axis)[0]) % 2 for axis in np.eye(3)) >= 2

    def spans(self, origin, direction, *, outward=True):
        """The stretches of the ray inside the surface, as ``(start, end)`` pairs of ray
        parameters in ascending order.

        Crossings are counted in and out (``outward``: whether the triangles' normals point
        out of the body), so that where separate parts interpenetrate (a hip ball inside the
        thigh and the trunk) their overlap is one stretch; an exit with nothing entered (an
        open part seen from inside, or the ray starting inside) is ignored.
        """
        hits, entering = self.crossings(origin, direction)
        if not outward:
            entering = ~entering
        return stretches_inside(hits, entering)

    def chord(self, point, direction, *, bridge=0.0):
        """Length of the surface's chord through ``point`` along unit ``direction``: the
        stretch of the line inside the body that holds the point, parts inside parts
        counted as one and parts less than ``bridge`` apart too (RobotExpressive's face
        plate and head: the plate's own chord would be a tenth of the head's); None where
        no stretch holds the point (it lies outside)."""
        return self.chords([point], direction, bridge=bridge)[0]

    def chords(self, points, direction, *, bridge=0.0):
        """:meth:`chord` through each of ``points`` along one ``direction``, the lines
        tested together."""
        return [_chord(line, entering, bridge) for line, entering
                in self.crossings_from(points, direction, line=True)]


def _chord(line, entering, bridge):
    """The stretch inside that holds ``t = 0`` of a line's crossings (see
    :meth:`RayCaster.chord`), or None."""
    stretches = stretches_inside(line, entering)
    merged = []
    for start, end in stretches:
        if merged and start - merged[-1][1] < bridge:
            merged[-1][1] = end
        else:
            merged.append([start, end])
    return next((end - start for start, end in merged if start <= 0 <= end), None)


def encloses_any(vertices, triangles, points):
    """Whether the surface of ``triangles`` encloses any of ``points`` (those within its
    bounds tested, by :meth:`RayCaster.encloses`)."""
    corners = np.asarray(vertices)[np.unique(triangles)]
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    points = np.asarray(points)[((points >= lo) & (points <= hi)).all(axis=1)]
    if not len(points):
        return False
    rays = RayCaster(vertices, triangles)
    return any(rays.encloses(point) for point in points)


def stretches_inside(hits, entering):
    """``(start, end)`` of the stretches inside, from ascending crossings counted in and out
    (an exit with nothing entered is ignored)."""
    spans, depth, start = [], 0, None
    for at, enters in zip(hits, entering):
        if enters:
            if depth == 0:
                start = at
            depth += 1
        elif depth > 0:
            depth -= 1
            if depth == 0:
                spans.append((float(start), float(at)))
    return spans


class SurfacePatches:
    """The triangles of a big surface near a point, found through a grid of their first
    corners, as a :class:`RayCaster` of their own (rays near a point of a scan without
    testing all of its triangles).

    Parameters
    ----------
    vertices : (v, 3) float64 ndarray
    triangles : (t, 3) int64 ndarray
    cell : float
        The grid's spacing, about the radius of the patches asked for, and longer than the
        surface's edges: a patch holds the triangles whose first corner lies within a cell
        more than its radius (1.7M triangles of an 856k-vertex scan: 0.12 s to index, the
        vertices' cells found once and each triangle's taken from its first corner).
    """

    def __init__(self, vertices, triangles, cell):
        self.vertices = np.asarray(vertices, dtype=np.float64)
        self.triangles = np.asarray(triangles, dtype=np.int64)
        self.cell = float(cell)
        self.low = self.vertices.min(axis=0)
        cells = ((self.vertices - self.low) * (1.0 / self.cell)).astype(np.int64)  # >= 0: floors
        self.shape = cells.max(axis=0) + 1
        keys = np.ravel_multi_index(cells.T, self.shape)[self.triangles[:, 0]]
        self.order = np.argsort(keys, kind="stable")
        self.keys = keys[self.order]

    def near(self, point, radius):
        """A :class:`RayCaster` of the triangles within ``radius`` of ``point`` (some a
        little farther), or None when there are none."""
        reach = radius + self.cell
        low = np.floor((point - reach - self.low) / self.cell).astype(np.int64)
        high = np.floor((point + reach - self.low) / self.cell).astype(np.int64)
        low, high = np.maximum(low, 0), np.minimum(high, self.shape - 1)
        if (high < low).any():
            return None
        ranges = np.meshgrid(*(np.arange(a, b + 1) for a, b in zip(low, high)), indexing="ij")
        keys = np.ravel_multi_index([r.ravel() for r in ranges], self.shape)
        starts = np.searchsorted(self.keys, keys, side="left")
        ends = np.searchsorted(self.keys, keys, side="right")
        found = np.concatenate([self.order[a:b] for a, b in zip(starts, ends)])
        corners = self.vertices[self.triangles[found, 0]]
        found = found[np.linalg.norm(corners - point, axis=1) <= reach]
        return RayCaster(self.vertices, self.triangles[found]) if len(found) else None

    def chord(self, entry, direction, length, within, *, outward=True):
        """The chord ``entry + s * direction`` (``0 <= s <= length``, ``direction`` of unit
        length) of another surface near this one (a proxy of it), each end moved to the
        nearest place within ``within`` where the line enters (first end) or leaves (second
        end) this surface; an end with no such place stays. Returns ``(entry, length)``.
        ``outward``: whether the triangles' normals point out of the body."""
        ends = []
        for at, entering in ((0.0, True), (length, False)):
            end = entry + direction * at
            rays = self.near(end, within)
            if rays is not None:
                hits, into = rays.crossings(end - direction * within, direction)
                hits, into = hits - within, into if outward else ~into
                hits = hits[(into == entering) & (np.abs(hits) <= within)]
                if len(hits):
                    end = end + direction * hits[np.argmin(np.abs(hits))]
            ends.append(end)
        return ends[0], max(float((ends[1] - ends[0]) @ direction), 0.0)
