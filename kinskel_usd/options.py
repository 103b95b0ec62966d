"""Option sets, each field with its unit and default.

Lengths are never in the input's units: the core works on the mesh scaled so its
bounding-box diagonal is 1 and answers in the input's units, so no default here depends
on whether a body is modelled in metres, decimetres or centimetres.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields


@dataclass(frozen=True)
class ContractionOptions:
    """Iterated Laplacian contraction (Au et al. 2008, eq. 1).

    Attributes
    ----------
    initial_contraction_weight : float
        W_L at the first iteration, in units of the mesh's resolution: times the
        bounding-box diagonal over ``sqrt(mean one-ring area)``. Default 0.3.
    contraction_growth : float
        s_L, the factor W_L grows by each iteration. Default 3.
    max_contraction_weight : float
        Cap on W_L (same scaling as the initial weight). Default 2048.
    attraction_weight : float
        W_H at the first iteration. Default 1.
    max_attraction_weight : float
        Cap on W_H. Default 1e4.
    volume_ratio_goal : float
        Stop once the enclosed volume falls below this fraction of the original. Default 1e-4.
    max_iterations : int
        Default 20.
    mollify : float
        Intrinsic mollification of edge lengths, as a fraction of the mean edge length,
        so that slivers keep finite cotangent weights. Default 1e-2.
    row_cap : float
        Laplacian rows whose diagonal exceeds this are scaled down to it. Default 1e4.
    """

    initial_contraction_weight: float = 0.3
    contraction_growth: float = 3.0
    max_contraction_weight: float = 2048.0
    attraction_weight: float = 1.0
    max_attraction_weight: float = 1e4
    volume_ratio_goal: float = 1e-4
    max_iterations: int = 20
    mollify: float = 1e-2
    row_cap: float = 1e4

    def key(self):
        """A string that changes whenever a field that changes the result changes."""
        return ";".join(f"{f.name}={getattr(self, f.name)!r}" for f in fields(self))


#: Values of :attr:`RigOptions.propose`.
PROPOSE_MODES = ("auto", "missing", "never")
#: Values of :attr:`RigOptions.spine`.
SPINE_DEPTHS = ("middle", "back")


@dataclass(frozen=True)
class RigOptions:
    """Options of :func:`kinskel_usd.rig`.

    Attributes
    ----------
    contraction : ContractionOptions
    neighbours : int
        k, the number of mesh vertices nearest a marker that stand for it (its
        one-ring on the contracted mesh), clamped to [8, 30]. Default 16.
    use_cache : bool
        Reuse a contraction computed before for the same mesh. Default True.
    cache_dir : str or None
        Where contractions are kept; None = ``$KINSKEL_CACHE_DIR`` or
        ``~/.cache/kinskel_usd``.
    weights : str
        ``"heat"``: bone-heat weights (Baran & Popovic 2007), smooth across joints;
        ``"rigid"``: every point follows its nearest bone. Default ``"heat"``.
    max_influences : int
        Joints that may move one point (heat weights). Default 4.
    propose : str
        Markers proposed from the mesh (:func:`kinskel_usd.propose_markers`):
        ``"auto"`` fills in the 19 standard joints when fewer than 9 markers are given
        (none, or a few corrections); ``"missing"`` fills in whichever of them are not
        given; ``"never"`` rigs the given markers only. A given marker always wins over a
        proposal for the same joint. Default ``"auto"``.
    front : (3,) tuple of float or None
        The direction the body faces, for proposals; None finds it from the toes.
    spine : str
        Where the hips, spine, neck and head joints sit between the body's front and back:
        ``"middle"``, as most game and DCC rigs have them (Mixamo-style, glTF samples);
        ``"back"``, nearer the real spine, as MakeHuman's skeleton has it. Default
        ``"middle"``.
    """

    contraction: ContractionOptions = field(default_factory=ContractionOptions)
    neighbours: int = 16
    use_cache: bool = True
    cache_dir: str | None = None
    weights: str = "heat"
    max_influences: int = 4
    propose: str = "auto"
    front: tuple | None = None
    spine: str = "middle"

    def __post_init__(self):
        from .errors import BadInputError

        if self.spine not in SPINE_DEPTHS:
            raise BadInputError(f"spine must be one of {', '.join(SPINE_DEPTHS)}, got "
                                f"{self.spine!r}")
        if self.propose not in PROPOSE_MODES:
            raise BadInputError(f"propose must be one of {', '.join(PROPOSE_MODES)}, got "
                                f"{self.propose!r}")
        if self.front is not None:
            front = tuple(float(x) for x in self.front)
            if len(front) != 3 or not all(map(math.isfinite, front)) or not any(front):
                raise BadInputError(f"front must be a non-zero 3-vector, got {self.front!r}")
            object.__setattr__(self, "front", front)

        if self.weights not in ("heat", "rigid"):
            raise BadInputError(f"weights must be 'heat' or 'rigid', got {self.weights!r}")
        if not 1 <= int(self.max_influences) <= 16:
            raise BadInputError(f"max_influences must be 1..16, got {self.max_influences!r}")


def axis_name(vector):
    """The axis a direction lies nearest, as ``"+Z"`` or ``"-X"`` (see :func:`axis_vector`)."""
    k = max(range(3), key=lambda i: abs(float(vector[i])))
    return ("+" if vector[k] > 0 else "-") + "XYZ"[k]


def axis_vector(text):
    """``"+Z"``, ``"-x"``, ``"Y"`` -> the unit vector along that axis, as a tuple."""
    from .errors import BadInputError

    value = str(text).strip().upper()
    sign = -1.0 if value.startswith("-") else 1.0
    letter = value.lstrip("+-")
    if letter not in ("X", "Y", "Z") or len(value) - len(letter) > 1:
        raise BadInputError(f"an axis must be X, Y or Z with an optional sign (+Z, -X), got {text!r}")
    vector = [0.0, 0.0, 0.0]
    vector["XYZ".index(letter)] = sign
    return tuple(vector)

