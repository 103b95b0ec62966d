import numpy as np

from kinskel_usd.geometry.frames import joint_frames

UP, FRONT = np.array([0, 1.0, 0]), np.array([0, 0, 1.0])


def _chain():
    # hips -> spine -> chest -> {neck, left arm -> forearm}; hips -> thigh -> knee -> foot -> toe
    names = ["Hips", "Spine", "Spine1", "Neck", "LeftArm", "LeftForeArm", "LeftUpLeg", "LeftLeg",
             "LeftFoot", "LeftToeBase"]
    positions = np.array([[0, 1, 0], [0, 1.2, 0], [0, 1.4, 0], [0, 1.55, 0], [0.2, 1.45, 0],
                          [0.4, 1.25, 0], [0.1, 0.95, 0], [0.1, 0.5, 0], [0.1, 0.08, 0],
                          [0.1, 0.02, 0.14]], float)
    parents = np.array([-1, 0, 1, 2, 2, 4, 0, 6, 7, 8])
    return names, positions, parents, np.arange(10)


def test_frames_are_rotations_with_y_along_the_bone_to_the_main_child():
    names, positions, parents, order = _chain()
    frames = joint_frames(positions, parents, order, up=UP, front=FRONT)
    rotation = frames[:, :3, :3]
    assert np.allclose(rotation @ rotation.transpose(0, 2, 1), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(rotation), 1)
    assert np.allclose(frames[:, :3, 3], positions)
    y = frames[:, :3, 1]
    assert np.allclose(y[0], [0, 1, 0])  # the hips point at the spine, not a leg
    assert np.allclose(y[2], [0, 1, 0])  # the chest at the neck, not an arm
    assert np.allclose(y[5], y[4])  # the forearm (a leaf) continues its parent
    # roll: +Z faces front wherever the bone is not along front
    assert (frames[:8, :3, 2] @ FRONT > 0.99).all()
    assert (frames[8:, :3, 2] @ UP > 0.9).all()  # foot and toe point forward: +Z is up
