import numpy as np
import pytest

from kinskel_usd.errors import BadInputError
from kinskel_usd.naming import joint_roles
from kinskel_usd.roles import CENTRE, LEFT, RIGHT, JointRoles


def test_names_are_read_once_into_roles_and_sides():
    roles = joint_roles(["Hips", "mixamorig:LeftUpLeg", "thigh_r", "Neck", "j07"])
    assert roles.roles == ("pelvis", "thigh", "thigh", "neck", None)
    assert roles.sides.tolist() == [CENTRE, LEFT, RIGHT, CENTRE, CENTRE]
    assert roles.thick.tolist() == [True, True, True, True, False]
    assert roles.sided.tolist() == [False, True, True, False, False]
    assert roles.having("neck", "head").tolist() == [False, False, False, True, False]


def test_roles_are_checked():
    with pytest.raises(BadInputError, match="not one of"):
        JointRoles(("elbowish",), [0])
    with pytest.raises(BadInputError, match="as many sides"):
        JointRoles(("hand", "hand"), [1])
    with pytest.raises(BadInputError, match="as many sides"):
        JointRoles(("hand",), [2])
    unknown = JointRoles.unknown(3)
    assert len(unknown) == 3 and not unknown.thick.any() and np.all(unknown.sides == 0)
