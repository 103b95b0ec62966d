"""Rays against triangle surfaces: crossings, entering, shared edges counted once."""
import numpy as np
import trimesh

from kinskel_usd.geometry.rays import RayCaster, stretches_inside


def _box():
    box = trimesh.creation.box(extents=(2.0, 2.0, 2.0))
    return np.asarray(box.vertices), np.asarray(box.faces)


def test_a_ray_through_a_box_enters_then_leaves():
    rays = RayCaster(*_box())
    distances, entering = rays.crossings(np.array([0.3, 0.2, -5.0]), np.array([0, 0, 1.0]))
    assert np.allclose(distances, [4.0, 6.0]) and entering.tolist() == [True, False]
    # distances are in the units of the direction
    distances, _ = rays.crossings(np.array([0.3, 0.2, -5.0]), np.array([0, 0, 2.0]))
    assert np.allclose(distances, [2.0, 3.0])


def test_a_ray_along_a_shared_edge_counts_each_crossing_once():
    rays = RayCaster(*_box())
    # the box's faces are split along their diagonals: aim at a diagonal through the middle
    distances, entering = rays.crossings(np.array([0.0, 0.0, -5.0]), np.array([0, 0, 1.0]))
    assert np.allclose(distances, [4.0, 6.0]) and entering.tolist() == [True, False]


def test_a_ray_grazing_an_edge_neither_enters_nor_leaves():
    # through the box's edge x = 1, z = 1 from the outside on both sides: the ray meets the
    # two faces there at one place, entering one and leaving the other. Counted as two
    # crossings in the wrong order, the next stretch inside never closed (a noisy scan's
    # folds put a proposed head joint 8 % of the height in front of the face)
    rays = RayCaster(*_box())
    origin, direction = np.array([0.0, 0.5, 2.0]), np.array([1.0, 0.0, -1.0])
    assert len(rays.crossings(origin, direction)[0]) == 0
    assert rays.spans(origin, direction) == []
    # and the same box beyond the graze is still entered and left
    boxes = np.concatenate([_box()[0], _box()[0] + [4.5, 0.0, -2.0]]), \
        np.concatenate([_box()[1], _box()[1] + 8])
    assert np.allclose(RayCaster(*boxes).spans(origin, direction), [(3.5, 5.0)])


def test_misses_and_rays_pointing_away_have_no_crossings():
    rays = RayCaster(*_box())
    assert len(rays.crossings(np.array([3.0, 0, -5.0]), np.array([0, 0, 1.0]))[0]) == 0
    assert len(rays.crossings(np.array([0.2, 0, -5.0]), np.array([0, 0, -1.0]))[0]) == 0


def test_crossings_agree_with_trimesh_on_a_sphere():
    sphere = trimesh.creation.icosphere(subdivisions=3)
    rays = RayCaster(np.asarray(sphere.vertices), np.asarray(sphere.faces))
    rng = np.random.default_rng(2)
    for _ in range(20):
        origin = rng.normal(size=3) * 0.3
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        distances, entering = rays.crossings(origin, direction)
        assert len(distances) == 1 and not entering[0]  # from inside: one exit
        hit = origin + distances[0] * direction
        _, gap, _ = trimesh.proximity.closest_point_naive(sphere, hit[None])
        assert gap[0] < 1e-9


def test_chords_are_measured_on_the_surface():
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=0.1)
    rays = RayCaster(sphere.vertices, sphere.faces)
    # through the centre: the diameter; from outside the surface: none
    assert abs(rays.chord(np.zeros(3), np.array([1.0, 0, 0])) - 0.2) < 1e-3
    assert rays.chord(np.array([0.0, 0, 0.5]), np.array([1.0, 0, 0])) is None


def _boxes(*centres, size=1.0):
    parts = [trimesh.creation.box(extents=(size, size, size)) for _ in centres]
    for part, centre in zip(parts, centres):
        part.apply_translation(centre)
    joined = trimesh.util.concatenate(parts)
    return np.asarray(joined.vertices), np.asarray(joined.faces)


def test_a_chord_spans_parts_inside_parts_and_parts_a_bridge_apart():
    across = np.array([1.0, 0, 0])
    # a small box inside a big one: the big one's chord, not the small one's
    big = trimesh.creation.box(extents=(4.0, 4.0, 4.0))
    small = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    nested = trimesh.util.concatenate([big, small])
    rays = RayCaster(nested.vertices, nested.faces)
    assert abs(rays.chord(np.zeros(3), across) - 4.0) < 1e-9
    # two boxes 0.05 apart (a face plate before a head): one chord with a bridge wider
    # than the gap, the box's own without
    vertices, triangles = _boxes([0.0, 0, 0], [1.05, 0, 0])
    rays = RayCaster(vertices, triangles)
    assert abs(rays.chord(np.zeros(3), across, bridge=0.1) - 2.05) < 1e-9
    assert abs(rays.chord(np.zeros(3), across) - 1.0) < 1e-9
    assert abs(rays.chord(np.zeros(3), across, bridge=0.01) - 1.0) < 1e-9
    # in the gap itself: outside, unless bridged
    assert rays.chord(np.array([0.525, 0, 0]), across) is None
    assert abs(rays.chord(np.array([0.525, 0, 0]), across, bridge=0.1) - 2.05) < 1e-9


def test_patches_hold_every_triangle_near_a_point():
    from kinskel_usd.geometry.rays import SurfacePatches

    sphere = trimesh.creation.icosphere(subdivisions=4)
    vertices, triangles = np.asarray(sphere.vertices), np.asarray(sphere.faces)
    patches = SurfacePatches(vertices, triangles, cell=0.1)
    point = np.array([0.0, 0.0, 1.0])
    rays = patches.near(point, 0.1)
    # every triangle with a corner within the radius is there
    corners = vertices[triangles]
    near = np.linalg.norm(corners - point, axis=2).min(axis=1) <= 0.1
    held = {tuple(c) for c in np.round(rays.v0, 12)}
    assert all(tuple(c) in held for c in np.round(corners[near, 0], 12))
    assert len(rays.v0) < len(triangles) / 4  # and not the whole sphere
    assert patches.near(np.array([5.0, 5.0, 5.0]), 0.1) is None


def test_a_chord_of_a_coarse_surface_ends_on_the_fine_one():
    from kinskel_usd.geometry.rays import SurfacePatches

    coarse = trimesh.creation.icosphere(subdivisions=1)
    fine = trimesh.creation.icosphere(subdivisions=5)
    rays = RayCaster(np.asarray(coarse.vertices), np.asarray(coarse.faces))
    origin, direction = np.array([0.31, 0.22, -3.0]), np.array([0.0, 0.0, 1.0])
    hits, _ = rays.crossings(origin, direction)
    entry, length = origin + direction * hits[0], hits[1] - hits[0]
    patches = SurfacePatches(np.asarray(fine.vertices), np.asarray(fine.faces), cell=0.2)
    refined, refined_length = patches.chord(entry, direction, length, 0.2)
    exact = np.sqrt(1 - 0.31 ** 2 - 0.22 ** 2)  # the unit sphere's half chord there
    assert abs(refined[2] + exact) < 2e-3 and abs(refined_length - 2 * exact) < 4e-3
    assert abs(entry[2] + exact) > 1e-2  # the coarse sphere's ends were off by more
    # with no surface that near, the ends stay
    same, same_length = patches.chord(entry, direction, length, 1e-6)
    assert np.allclose(same, entry) and same_length == length


def test_a_surface_far_from_the_origin_is_hit_as_near_it():
    # the first test of crossings takes the squared distance of each triangle's centre from
    # the line as dot products: rounding grows with the coordinates, and is allowed for
    vertices, faces = _box()
    for shift in (0.0, 1e4, 1e7):
        rays = RayCaster(vertices + shift, faces)
        origin = np.array([0.0, 0.0, -5.0]) + shift  # along the diagonal of two faces
        distances, entering = rays.crossings(origin, np.array([0, 0, 1.0]))
        assert np.allclose(distances, [4.0, 6.0]) and entering.tolist() == [True, False], shift
        grazing = np.array([0.0, 0.5, 2.0]) + shift
        assert len(rays.crossings(grazing, np.array([1.0, 0.0, -1.0]))[0]) == 0, shift
        # a ray from far away, as the arms' rays come from two heights above the body
        far = rays.crossings(np.array([0.3, 0.2, -1e3]) + shift, np.array([0, 0, 1.0]))[0]
        assert np.allclose(far, [999.0, 1001.0]), shift


def test_rays_cast_together_cross_where_each_cast_alone_does(monkeypatch):
    import kinskel_usd.geometry.rays as rays_module

    boxes = np.concatenate([_box()[0], _box()[0] * 0.5 + [0.2, 0.1, 0.0]]), \
        np.concatenate([_box()[1], _box()[1] + 8])
    rays = RayCaster(*boxes)
    rng = np.random.default_rng(5)
    origins = rng.uniform(-1.5, 1.5, size=(40, 3))
    direction = np.array([0.3, -1.0, 0.2])
    # a few to a group, as a big surface's rays are taken
    monkeypatch.setattr(rays_module, "RAY_TESTS", 3 * len(rays.centres))
    together = rays.crossings_from(origins, direction)
    assert sum(len(t) for t, _ in together) > 20
    for origin, (distances, entering) in zip(origins, together):
        alone, entering_alone = rays.crossings(origin, direction)
        assert np.array_equal(distances, alone) and np.array_equal(entering, entering_alone)
    # a chord is the stretch of the whole line through the point, either way from it
    chords = rays.chords(origins, direction)
    assert sum(c is not None for c in chords) > 5
    for origin, chord in zip(origins, chords):
        ahead, into_ahead = rays.crossings(origin, direction)
        behind, into_behind = rays.crossings(origin, -direction)
        line = np.concatenate([-behind[::-1], ahead])
        stretches = stretches_inside(line, np.concatenate([~into_behind[::-1], into_ahead]))
        held = [b - a for a, b in stretches if a <= 0 <= b]
        assert (chord is None and not held) or np.isclose(chord, held[0])
