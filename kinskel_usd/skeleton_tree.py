"""Joint trees given as parent indices: checks, traversal and forward kinematics.

One convention for the whole package: joint ``j``'s parent is ``parents[j]``, ``-1`` for a
root. A skeleton (:class:`~kinskel_usd.model.Skeleton`, a BVH clip) keeps its joints in an
order where every parent comes before its children; the graph stage builds trees in any
order and puts them in that order with :func:`topological_order` and :func:`reindexed`.
Transforms are ``(..., k, 4, 4)`` matrices for column vectors.
"""
from __future__ import annotations

import numpy as np

from .errors import BadInputError


def checked_parents(parents, count=None, *, ordered=True, name="skeleton"):
    """``parents`` as a ``(k,)`` int64 array, or a :class:`BadInputError` saying what is wrong.

    Parameters
    ----------
    parents : (k,) array_like of int
    count : int, optional
        The number of joints the tree must have.
    ordered : bool
        Require every parent to come before its child (which also rules out cycles).
    name : str
        What the tree belongs to, for the message.
    """
    array = np.asarray(parents)
    if array.ndim != 1 or (array.size and not np.issubdtype(array.dtype, np.integer)):
        raise BadInputError(f"{name}: parents must be a 1-D array of joint indices, got "
                            f"shape {array.shape} of {array.dtype}")
    array = array.astype(np.int64)
    if count is not None and len(array) != count:
        raise BadInputError(f"{name}: {len(array)} parents for {count} joints")
    bad = np.flatnonzero((array < -1) | (array >= len(array)))
    if len(bad):
        raise BadInputError(f"{name}: joint {int(bad[0])} has parent {int(array[bad[0]])}, "
                            f"outside -1..{len(array) - 1}")
    if ordered:
        late = np.flatnonzero(array >= np.arange(len(array)))
        if len(late):
            raise BadInputError(f"{name}: joint {int(late[0])} comes before its parent "
                                f"{int(array[late[0]])} (parents must come first)")
    return array


def children_lists(parents):
    """The children of every joint, each list in ascending joint order."""
    children = [[] for _ in range(len(parents))]
    for j, p in enumerate(parents):
        if p >= 0:
            children[p].append(j)
    return children


def topological_order(parents, roots=None):
    """Joint indices with every parent before its children: breadth first from each root
    (ascending), children in ascending order.

    Parameters
    ----------
    parents : (k,) int array
        Any order; a tree or a forest.
    roots : int or sequence of int, optional
        Where to start; default every joint whose parent is -1. Joints not below them are
        left out.
    """
    parents = np.asarray(parents)
    if roots is None:
        roots = np.flatnonzero(parents < 0)
    children = children_lists(parents)
    order = []
    for root in np.atleast_1d(roots):
        queue, head = [int(root)], 0
        while head < len(queue):
            j = queue[head]
            head += 1
            queue.extend(children[j])
        order.extend(queue)
    return np.array(order, dtype=np.int64)


def reindexed(parents, order):
    """The parents of the joints taken in ``order``: ``new[i]`` is the position in
    ``order`` of the parent of joint ``order[i]`` (-1 for a root)."""
    order = np.asarray(order, dtype=np.int64)
    position = np.full(len(parents), -1, dtype=np.int64)
    position[order] = np.arange(len(order))
    old = np.asarray(parents, dtype=np.int64)[order]
    return np.where(old >= 0, position[np.maximum(old, 0)], -1)


def subtree_sizes(parents):
    """How many joints each joint's subtree holds, itself included, ``(k,)``."""
    size = np.ones(len(parents), dtype=np.int64)
    for j in reversed(topological_order(parents)):
        if parents[j] >= 0:
            size[parents[j]] += size[j]
    return size


def forward_kinematics(local, parents):
    """Joint-to-world matrices ``(..., k, 4, 4)`` from joint-to-parent ones (parents first)."""
    local = np.asarray(local, dtype=np.float64)
    world = local.copy()
    for j, p in enumerate(parents):
        if p >= 0:
            world[..., j, :, :] = world[..., p, :, :] @ local[..., j, :, :]
    return world


def local_from_world(world, parents):
    """Joint-to-parent matrices ``(..., k, 4, 4)`` from joint-to-world ones (roots keep
    their world matrix)."""
    world = np.asarray(world, dtype=np.float64)
    local = world.copy()
    for j, p in enumerate(parents):
        if p >= 0:
            local[..., j, :, :] = np.linalg.inv(world[..., p, :, :]) @ world[..., j, :, :]
    return local
