"""Feet in contact with the floor are pinned by two-bone IK and never sink."""
import numpy as np

from kinskel_usd.motion.foot_contacts import Leg, contacts, legs_of, pin_feet, skate_ratio

UP = np.array([0.0, 1.0, 0.0])
PARENTS = np.array([-1, 0, 1, 2, 3])  # hips, thigh, shin, foot, toe
NAMES = ["Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase"]


def _sliding_leg(frames=60, fps=30.0):
    """A straight leg standing on the floor while the whole body slides forward 1 mm a
    frame (a skating foot), knee slightly bent."""
    rest = np.array([[0, 1.0, 0], [0.1, 0.95, 0], [0.1, 0.5, 0.03], [0.1, 0.06, 0],
                     [0.1, 0.01, 0.12]])
    world = np.tile(np.eye(4), (frames, 5, 1, 1))
    for f in range(frames):
        world[f, :, :3, 3] = rest + [0, 0, 0.001 * f]
    return world, fps


def test_legs_are_found_by_role_and_side():
    assert legs_of(NAMES, PARENTS) == [Leg(1, 2, 3, 4)]
    assert legs_of(["Hips", "a", "b", "c"], PARENTS[:4]) == []


def test_a_skating_foot_is_pinned_and_stays_above_the_floor():
    world, fps = _sliding_leg()
    ankle = world[:, 3, :3, 3]
    touching, floor = contacts(ankle, UP, fps, height=1.0)
    assert touching.all() and abs(floor - 0.06) < 1e-9
    assert skate_ratio(ankle, UP, fps, 1.0) == 0.0  # 3 cm/s is below the skate speed
    fixed, report = pin_feet(world, PARENTS, legs_of(NAMES, PARENTS), up=UP, fps=fps, height=1.0)
    pinned = fixed[:, 3, :3, 3]
    assert np.abs(pinned - pinned[0]).max() < 1e-6  # the ankle no longer slides
    assert (fixed[:, 3, 1, 3] >= floor - 1e-9).all()  # ankle and toe above their floors
    assert (fixed[:, 4, 1, 3] >= 0.01 - 1e-9).all()
    # the hip still travels with the body; the leg keeps its lengths
    assert np.allclose(fixed[:, 1, :3, 3], world[:, 1, :3, 3])
    for a, b in ((1, 2), (2, 3)):
        lengths = np.linalg.norm(fixed[:, a, :3, 3] - fixed[:, b, :3, 3], axis=1)
        assert np.allclose(lengths, lengths[0], atol=1e-9)
    assert report  # the contact spans are reported per ankle
