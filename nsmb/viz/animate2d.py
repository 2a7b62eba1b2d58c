"""matplotlib animation of a planar replay: GIF through pillow, MP4 through ffmpeg.

The shapes' planar outlines (:meth:`Shape.outline`) are drawn at each frame's
poses, with the contact normals (blue), the mean contact forces on body ``a``
(magenta, scaled like the HTML replay), stick/slip markers (green/orange) and
impacts (red rings). One animation frame per replay frame (:mod:`nsmb.viz.frames`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from nsmb.viz.frames import SLIP, STICK, Frames
from nsmb.viz.replay_data import ReplayData
from nsmb.viz.scene import VisualScene, scene_bounds
from nsmb.viz.style import COLOR_FORCE, COLOR_IMPACT, COLOR_NORMAL, COLOR_SLIP, COLOR_STICK


def _hex(c: int) -> str:
    return f"#{int(c):06x}"


def ffmpeg_available() -> bool:
    """Whether matplotlib finds an ffmpeg executable (needed for MP4)."""
    from matplotlib.animation import FFMpegWriter

    return bool(FFMpegWriter.isAvailable())


def write_animation(path: str | Path, scene: VisualScene, data: ReplayData, frames: Frames, *,
                    dpi: int = 80, figsize: tuple[float, float] = (6.0, 4.5),
                    force_scale: float | None = None) -> int:
    """Write the planar animation to ``path`` (``.gif`` via pillow, ``.mp4`` via ffmpeg).

    Returns the number of frames written.

    Raises
    ------
    ValueError
        If the scene is not planar, the suffix is neither .gif nor .mp4, an MP4
        is asked for without ffmpeg, or the scene does not match the trajectory.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter
    from matplotlib.patches import Polygon

    path = Path(path)
    suffix = path.suffix.lower()
    if not scene.planar:
        raise ValueError(f"the matplotlib animation is for planar scenes; {scene.name!r} is "
                         "spatial (use --html)")
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"animation path must end in .gif or .mp4, got {str(path)!r}")
    if suffix == ".mp4" and not ffmpeg_available():
        raise ValueError("MP4 output needs an ffmpeg executable on PATH; write a .gif instead")
    scene.check(data.q.shape[1])
    nc = scene.n_contacts
    if nc != data.n_contacts:
        raise ValueError(f"scene {scene.name!r} has {nc} contacts but the trajectory has "
                         f"{data.n_contacts}")

    K = frames.n_frames
    qs = data.q[frames.index]
    poses = np.stack([scene.poses(q) for q in qs])
    lo, hi = scene_bounds(scene, poses)
    size = float(max(hi[0] - lo[0], hi[1] - lo[1], 1e-3))
    pad = 0.12 * size

    fig, ax = plt.subplots(figsize=figsize, dpi=dpi)
    ax.set_aspect("equal")
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"nsmb replay: {scene.name}", fontsize=10)
    if scene.caption:
        import textwrap

        fig.subplots_adjust(bottom=0.3)
        fig.text(0.02, 0.02, textwrap.fill(scene.caption, 110), fontsize=5.5, va="bottom")

    items = []  # (body index, visual, polygon patch, line artists)
    for j, body in enumerate(scene.bodies):
        for v in body.visuals:
            ol = v.shape.outline()
            patch = Polygon(ol.polygon, closed=True, facecolor=_hex(v.color), edgecolor="k",
                            lw=0.6, alpha=v.opacity, zorder=2)
            ax.add_patch(patch)
            lines = [ax.plot([], [], "k-", lw=0.8, zorder=3)[0] for _ in ol.lines]
            items.append((j, v, ol, patch, lines))

    if nc:
        fr_c = [scene.contact_frames(qs[k], poses[k]) for k in range(K)]
        P = np.stack([f[0] for f in fr_c])[:, :, :2]
        N = np.stack([f[1] for f in fr_c])[:, :, :2]
        Tg = np.stack([f[2] for f in fr_c])[:, :, :2]
        F = frames.force_n[:, :, None] * N + frames.force_t[:, :nc, None] * Tg
        fmax = float(np.linalg.norm(F, axis=2).max())
        fscale = force_scale or (0.4 * size / fmax if fmax > 0 else 1.0)
        nlen = 0.15 * size
        qn = ax.quiver(P[0, :, 0], P[0, :, 1], N[0, :, 0] * nlen, N[0, :, 1] * nlen,
                       angles="xy", scale_units="xy", scale=1.0, color=_hex(COLOR_NORMAL),
                       width=0.004, zorder=4)
        qf = ax.quiver(P[0, :, 0], P[0, :, 1], F[0, :, 0] * fscale, F[0, :, 1] * fscale,
                       angles="xy", scale_units="xy", scale=1.0, color=_hex(COLOR_FORCE),
                       width=0.006, zorder=5)
        marks = ax.scatter(P[0, :, 0], P[0, :, 1], s=30, zorder=6, edgecolors="k",
                           linewidths=0.4)
        rings = ax.scatter(P[0, :, 0], P[0, :, 1], s=0, facecolors="none",
                           edgecolors=_hex(COLOR_IMPACT), linewidths=2.0, zorder=7)
    label = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=9)

    def draw(k: int):
        for j, v, ol, patch, lines in items:
            T = poses[k, j] @ v.offset
            R, p = T[:2, :2], T[:2, 3]
            patch.set_xy(ol.polygon @ R.T + p)
            for ln, seg in zip(lines, ol.lines, strict=True):
                xy = seg @ R.T + p
                ln.set_data(xy[:, 0], xy[:, 1])
        if nc:
            qn.set_offsets(P[k])
            qn.set_UVC(N[k, :, 0] * nlen, N[k, :, 1] * nlen)
            qf.set_offsets(P[k])
            qf.set_UVC(F[k, :, 0] * fscale, F[k, :, 1] * fscale)
            st = frames.state[k]
            cols = [_hex(COLOR_STICK) if s == STICK else _hex(COLOR_SLIP) if s == SLIP
                    else "white" for s in st]
            marks.set_offsets(P[k])
            marks.set_facecolors(cols)
            rings.set_offsets(P[k])
            rings.set_sizes(np.where(frames.impact[k], 250.0, 0.0))
        label.set_text(f"t = {frames.times[k]:.3f} s   (frame {k + 1}/{K})")
        return []

    anim = FuncAnimation(fig, draw, frames=K, blit=False)
    if suffix == ".gif":
        writer = PillowWriter(fps=frames.fps)
    else:
        writer = FFMpegWriter(fps=frames.fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
    try:
        anim.save(str(path), writer=writer, dpi=dpi)
    finally:
        plt.close(fig)
    return K
