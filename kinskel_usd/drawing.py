"""Pictures of meshes and skeletons, drawn with matplotlib on the CPU (no screen needed).

Plain data in (points, triangles, joints), a PNG or GIF out. matplotlib is an optional
extra: ``pip install "kinskel_usd[preview]"``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import KinskelError

#: Colours of the drawing, as RGB in 0..1; the joint dots' colour appears nowhere else.
MESH_LIGHT, MESH_DARK = np.array([0.86, 0.86, 0.88]), np.array([0.42, 0.44, 0.50])
BONE = "#f28e2b"
JOINT = (1.0, 0.0, 0.0)
BACKGROUND = "white"


def _pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise KinskelError("pictures need matplotlib: pip install 'kinskel_usd[preview]'") from None
    return plt


@dataclass(frozen=True)
class View:
    """A projection: image x along ``across``, image y along ``up``, looking along ``depth``."""

    name: str
    across: np.ndarray
    up: np.ndarray
    depth: np.ndarray


def body_views(up, front):
    """Front and side views of a body standing along ``up`` and facing ``front``."""
    up = np.asarray(up, float) / np.linalg.norm(up)
    front = np.asarray(front, float) / np.linalg.norm(front)
    left = np.cross(up, front)
    return [View("front", left, up, -front), View("side", front, up, left)]


def _draw_mesh(axes, points, triangles, view):
    from matplotlib.collections import PolyCollection

    corners = points[triangles]
    flat = np.stack([corners @ view.across, corners @ view.up], axis=-1)
    normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    light = np.abs(normal @ view.depth)
    order = np.argsort((corners.mean(axis=1) @ view.depth))[::-1]  # far first
    colours = MESH_DARK + light[order, None] * (MESH_LIGHT - MESH_DARK)
    axes.add_collection(PolyCollection(flat[order], facecolors=colours, edgecolors="none",
                                       antialiased=False))


def _draw_skeleton(axes, positions, parents, names, view, labels=True):
    flat = np.stack([positions @ view.across, positions @ view.up], axis=1)
    for j, p in enumerate(parents):
        if p >= 0:
            axes.plot(flat[[p, j], 0], flat[[p, j], 1], color=BONE, lw=2, zorder=3)
    axes.scatter(flat[:, 0], flat[:, 1], s=22, color=JOINT, zorder=4, edgecolors="none")
    if labels:
        for (x, y), name in zip(flat, names):
            axes.annotate(name, (x, y), fontsize=5, xytext=(3, 2), textcoords="offset points",
                          zorder=5)
    return flat


def _frame(axes, points, view, margin=0.05):
    x, y = points @ view.across, points @ view.up
    pad = margin * max(np.ptp(x), np.ptp(y))
    axes.set_xlim(x.min() - pad, x.max() + pad)
    axes.set_ylim(y.min() - pad, y.max() + pad)
    axes.set_aspect("equal")
    axes.axis("off")


def skeleton_picture(path, points, triangles, positions, parents, names, *, up, front,
                     skeleton=True, title=None, dpi=100):
    """Front and side views of a mesh with its skeleton over it, as a PNG.

    Returns
    -------
    dict of str to (k, 2) float ndarray
        Pixel coordinates (x right, y down) of every joint in each view, for checking.
    """
    plt = _pyplot()
    views = body_views(up, front)
    figure, axes = plt.subplots(1, len(views), figsize=(4 * len(views), 6), dpi=dpi,
                                facecolor=BACKGROUND)
    pixels = {}
    for ax, view in zip(axes, views):
        _draw_mesh(ax, points, triangles, view)
        _frame(ax, points, view)
        ax.set_title(view.name, fontsize=9)
        if skeleton:
            flat = _draw_skeleton(ax, positions, parents, names, view)
        else:
            flat = np.stack([positions @ view.across, positions @ view.up], axis=1)
        pixels[view.name] = flat
    if title:
        figure.suptitle(title, fontsize=10)
    figure.canvas.draw()
    height = figure.canvas.get_width_height()[1]
    for ax, view in zip(axes, views):
        shown = ax.transData.transform(pixels[view.name])
        pixels[view.name] = np.stack([shown[:, 0], height - shown[:, 1]], axis=1)
    figure.savefig(path, dpi=dpi, facecolor=BACKGROUND)
    plt.close(figure)
    return pixels


def contact_sheet(path, frames, triangles, joints, parents, *, up, front, columns=4, dpi=80,
                  gif=False, fps=12):
    """Frames of an animation, side view: a PNG grid, or a GIF.

    Parameters
    ----------
    frames : list of (time, (n, 3) points, (k, 3) joint positions)
    """
    plt = _pyplot()
    view = body_views(up, front)[1]
    everything = np.concatenate([p for _, p, _ in frames])
    if gif:
        from matplotlib.animation import FuncAnimation, PillowWriter

        figure, ax = plt.subplots(figsize=(4, 6), dpi=dpi, facecolor=BACKGROUND)

        def draw(i):
            ax.clear()
            time, points, positions = frames[i]
            _draw_mesh(ax, points, triangles, view)
            _draw_skeleton(ax, positions, parents, [], view, labels=False)
            _frame(ax, everything, view)
            ax.set_title(f"frame {time:g}", fontsize=8)

        FuncAnimation(figure, draw, frames=len(frames)).save(path, writer=PillowWriter(fps=fps))
        plt.close(figure)
        return
    rows = int(np.ceil(len(frames) / columns))
    figure, axes = plt.subplots(rows, columns, figsize=(3 * columns, 4.5 * rows), dpi=dpi,
                                facecolor=BACKGROUND, squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    for ax, (time, points, positions) in zip(axes.ravel(), frames):
        _draw_mesh(ax, points, triangles, view)
        _draw_skeleton(ax, positions, parents, [], view, labels=False)
        _frame(ax, everything, view)
        ax.set_title(f"frame {time:g}", fontsize=8)
    figure.savefig(path, dpi=dpi, facecolor=BACKGROUND)
    plt.close(figure)


def contraction_picture(path, stages, triangles, *, up, front, dpi=80):
    """The mesh at several contraction iterations, front view (after the paper's Figure 1).

    Parameters
    ----------
    stages : list of (label, (n, 3) points)
    """
    plt = _pyplot()
    view = body_views(up, front)[0]
    figure, axes = plt.subplots(1, len(stages), figsize=(3 * len(stages), 5), dpi=dpi,
                                facecolor=BACKGROUND)
    everything = stages[0][1]
    for k, (ax, (label, points)) in enumerate(zip(np.atleast_1d(axes), stages)):
        _draw_mesh(ax, points, triangles, view)
        if k:  # a contracted mesh is thin: show its vertices too
            ax.scatter(points @ view.across, points @ view.up, s=0.3, color=MESH_DARK, zorder=2)
        _frame(ax, everything, view)
        ax.set_title(label, fontsize=9)
    figure.savefig(path, dpi=dpi, facecolor=BACKGROUND)
    plt.close(figure)
