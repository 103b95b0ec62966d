"""The body parts a joint can stand for, and which side of the body it is on.

This is vocabulary, not parsing: :mod:`kinskel_usd.naming` reads roles and sides from joint
names once, where a pipeline starts, and the geometry and motion cores take them as a
:class:`JointRoles`, so a stage that proposes joints from the mesh can hand over roles of
its own without inventing names.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import BadInputError

#: Side codes in :attr:`JointRoles.sides`.
LEFT, RIGHT, CENTRE = 1, -1, 0

#: Every role a joint can have (None: unknown).
ROLES = ("pelvis", "spine", "neck", "head", "clavicle", "upper_arm", "forearm", "hand",
         "thigh", "shin", "foot", "toe")
#: The limb chains, root to tip.
ARM = ("clavicle", "upper_arm", "forearm", "hand")
LEG = ("thigh", "shin", "foot", "toe")
#: Roles whose joints sit in thick parts of the body (pelvis, trunk, limb roots).
THICK_ROLES = frozenset({"pelvis", "spine", "neck", "head", "clavicle", "upper_arm", "thigh"})


@dataclass(frozen=True)
class JointRoles:
    """The role and side of each of ``k`` joints.

    Attributes
    ----------
    roles : tuple of (str or None)
        One of :data:`ROLES`, or None where nothing is known.
    sides : (k,) int8 ndarray
        :data:`LEFT`, :data:`RIGHT` or :data:`CENTRE`.
    """

    roles: tuple
    sides: np.ndarray

    def __post_init__(self):
        roles = tuple(None if r is None else str(r) for r in self.roles)
        unknown = [r for r in roles if r is not None and r not in ROLES]
        if unknown:
            raise BadInputError(f"joint roles: {unknown[0]!r} is not one of {', '.join(ROLES)}")
        sides = np.asarray(self.sides, dtype=np.int8).ravel()
        if len(sides) != len(roles) or not np.isin(sides, (LEFT, RIGHT, CENTRE)).all():
            raise BadInputError(f"joint roles: {len(roles)} roles need as many sides of "
                                f"{LEFT}, {RIGHT} or {CENTRE}, got {sides.tolist()}")
        object.__setattr__(self, "roles", roles)
        object.__setattr__(self, "sides", sides)

    @classmethod
    def unknown(cls, count):
        """``count`` joints about which nothing is known."""
        return cls((None,) * count, np.zeros(count, dtype=np.int8))

    def __len__(self):
        return len(self.roles)

    def having(self, *roles):
        """``(k,)`` bool: whether each joint has one of ``roles``."""
        return np.array([r in roles for r in self.roles], dtype=bool)

    @property
    def thick(self):
        """``(k,)`` bool: joints in thick parts of the body (:data:`THICK_ROLES`)."""
        return self.having(*THICK_ROLES)

    @property
    def sided(self):
        """``(k,)`` bool: joints on the left or right."""
        return self.sides != CENTRE
