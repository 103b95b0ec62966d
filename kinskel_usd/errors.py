"""The exceptions kinskel_usd raises.

Every error the library raises on purpose is a :class:`KinskelError`. The CLI turns
:class:`BadInputError` into exit code 2 and any other :class:`KinskelError` (such as
:class:`ImplausibleRigError`) into exit code 1, printing the message as one line.
"""


class KinskelError(Exception):
    """Base class of every error kinskel_usd raises on purpose."""


class BadInputError(KinskelError, ValueError):
    """The input (a file, a prim, a marker, an argument) cannot be used as it is.

    The message names the file, prim or joint and says what is wrong.
    """


class ContractionError(KinskelError):
    """Mesh contraction produced a result that cannot be used (e.g. non-finite points)."""


class ImplausibleRigError(KinskelError):
    """The rig came out in a way no rig is made (a leg hanging from an arm, a left joint from
    a right one), so it is not written: exit code 1. The message names the joints."""


class ImplausibleMotionError(KinskelError):
    """A retargeted motion failed a check (upside down, limbs off their source, a root
    that does not travel), so it is not written: exit code 1. The message says which."""


class NotHumanoidError(BadInputError):
    """Markers were to be proposed, but the mesh is not a humanoid standing on its feet (or
    its limbs cannot be found). ``part`` names what was not found: ``"arm"``, ``"leg"``,
    ``"head"`` or None."""

    def __init__(self, message, part=None):
        super().__init__(message)
        self.part = part

    def __reduce__(self):  # pickled with its part (the CLI rigs in two processes)
        return type(self), (str(self), self.part)
