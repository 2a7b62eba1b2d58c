"""matplotlib animation of a replay: GIF through pillow, MP4 through ffmpeg.

Planar scenes draw the shapes' planar outlines (:meth:`Shape.outline`) in the
world x–y plane. Spatial scenes (6-DOF arms, the sphere and walls) are drawn as an
**orthographic projection of the same visual geometry** the HTML replay uploads:
each shape's trimesh vertices are placed at the frame's pose, projected onto the
image plane normal to the scene's camera direction (``VisualScene.camera_dir``,
z up), and filled as the convex hull of the projection (exact silhouettes for
the convex shapes of :mod:`nsmb.viz.shapes`), painted back to front.

On top: the contact normals (blue), the mean contact forces on body ``a``
(magenta, scaled like the HTML replay), stick/slip markers (green/orange) and
impacts (red rings). One animation frame per replay frame (:mod:`nsmb.viz.frames`).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from nsmb.viz.frames import SLIP, STICK, Frames
from nsmb.viz.replay_data import ReplayData
from nsmb.viz.scene import VisualScene, scene_bounds
from nsmb.viz.style import COLOR_FORCE, COLOR_IMPACT, COLOR_NORMAL, COLOR_SLIP, COLOR_STICK

DEFAULT_CAMERA_DIR = (1.0, -1.4, 0.8)  # as the HTML replay's spatial camera


def _hex(c: int) -> str:
    return f"#{int(c):06x}"


def ffmpeg_executable() -> str | None:
    """An ffmpeg for MP4: matplotlib's ``animation.ffmpeg_path``, ``ffmpeg`` on PATH, or the
    binary shipped by the ``imageio-ffmpeg`` wheel (``pip install imageio-ffmpeg``); None."""
    import matplotlib

    for name in (matplotlib.rcParams["animation.ffmpeg_path"], "ffmpeg"):
        exe = shutil.which(name)
        if exe:
            return exe
    try:
        import imageio_ffmpeg
    except ImportError:
        return None
    try:
        return imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError:  # the wheel's binary is missing
        return None


def ffmpeg_available() -> bool:
    """Whether an ffmpeg executable is found (needed for MP4), see :func:`ffmpeg_executable`."""
    return ffmpeg_executable() is not None


def view_basis(camera_dir) -> np.ndarray:
    """Rows ``(e_x, e_y, w)``: image right, image up and the unit direction towards the camera
    (world z projects upwards unless the camera looks along z)."""
    w = np.asarray(camera_dir if camera_dir is not None else DEFAULT_CAMERA_DIR, dtype=float)
    if w.shape != (3,) or not np.all(np.isfinite(w)) or np.linalg.norm(w) == 0:
        raise ValueError(f"camera_dir must be a finite non-zero 3-vector, got {camera_dir!r}")
    w = w / np.linalg.norm(w)
    up = np.array([0.0, 0.0, 1.0]) if abs(w[2]) < 0.99 else np.array([0.0, 1.0, 0.0])
    ex = np.cross(up, w)
    ex /= np.linalg.norm(ex)
    return np.stack([ex, np.cross(w, ex), w])


def _hull_2d(pts: np.ndarray) -> np.ndarray:
    """Convex hull (counter-clockwise polygon) of 2-D points (Andrew's monotone chain)."""
    p = np.unique(np.round(pts, 12), axis=0)
    if len(p) < 3:
        return p

    def half(points):
        out: list = []
        for q in points:
            while len(out) >= 2:
                a, b = out[-2], out[-1]
                if (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]) > 0:
                    break
                out.pop()
            out.append(q)
        return out

    lower, upper = half(p), half(p[::-1])
    return np.array(lower[:-1] + upper[:-1])


def _text_image(text: str, width_px: float, dpi: int, fontsize: float = 6.0) -> np.ndarray:
    """``text`` wrapped and rendered once to an RGBA array ``width_px`` wide (a caption drawn
    as an image: re-laying out hundreds of glyphs on every frame dominated the GIF's time)."""
    import textwrap

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    wrapped = textwrap.fill(text, int(1.6 * width_px / fontsize * 80 / dpi))
    n_lines = wrapped.count("\n") + 1
    fig = Figure(figsize=(width_px / dpi, (n_lines + 1) * fontsize * 1.3 / 72), dpi=dpi)
    FigureCanvasAgg(fig)
    fig.text(0.02, 0.5, wrapped, fontsize=fontsize, va="center")
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba()).copy()


def write_animation(path: str | Path, scene: VisualScene, data: ReplayData, frames: Frames, *,
                    dpi: int = 80, figsize: tuple[float, float] = (6.0, 4.5),
                    force_scale: float | None = None) -> int:
    """Write the animation to ``path`` (``.gif`` via pillow, ``.mp4`` via ffmpeg).

    Planar scenes are drawn in their plane, spatial scenes as an orthographic
    projection along the scene's camera direction. Returns the number of frames written.

    Raises
    ------
    ValueError
        If the suffix is neither .gif nor .mp4, an MP4 is asked for without ffmpeg,
        or the scene does not match the trajectory.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter
    from matplotlib.patches import Polygon

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"animation path must end in .gif or .mp4, got {str(path)!r}")
    exe = ffmpeg_executable() if suffix == ".mp4" else None
    if suffix == ".mp4" and exe is None:
        raise ValueError("MP4 output needs an ffmpeg executable (on PATH, or `pip install "
                         "imageio-ffmpeg`); write a .gif instead")
    scene.check(data.q.shape[1])
    nc = scene.n_contacts
    if nc != data.n_contacts:
        raise ValueError(f"scene {scene.name!r} has {nc} contacts but the trajectory has "
                         f"{data.n_contacts}")

    K = frames.n_frames
    qs = data.q[frames.index]
    poses = np.stack([scene.poses(q) for q in qs])
    basis = None if scene.planar else view_basis(scene.camera_dir)

    def to_image(P: np.ndarray) -> np.ndarray:  # (..., 3) world -> (..., 2) image
        return P[..., :2] if basis is None else P @ basis[:2].T

    # per visual: planar outline, or the mesh's hull vertices (spatial)
    items = []  # (body index, visual, outline or local vertices)
    for j, body in enumerate(scene.bodies):
        for v in body.visuals:
            if basis is None:
                items.append((j, v, v.shape.outline()))
            else:
                mesh = v.shape.mesh()
                verts = np.asarray(mesh.convex_hull.vertices, dtype=float)
                items.append((j, v, verts))

    def world_verts(k: int, j: int, v, verts) -> np.ndarray:
        T = poses[k, j] @ v.offset
        return verts @ T[:3, :3].T + T[:3, 3]

    if basis is None:
        lo, hi = scene_bounds(scene, poses)
        lo, hi = lo[:2], hi[:2]
    else:
        pts = [to_image(world_verts(k, j, v, verts)) for k in range(K)
               for j, v, verts in items if scene.bodies[j].frame_camera]
        if pts:
            allp = np.vstack(pts)
            lo, hi = allp.min(axis=0), allp.max(axis=0)
        else:
            lo, hi = np.full(2, -1.0), np.full(2, 1.0)
    size = float(max(hi[0] - lo[0], hi[1] - lo[1], 1e-3))
    pad = 0.12 * size

    fig, ax = plt.subplots(figsize=figsize, dpi=dpi)
    ax.set_aspect("equal")
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    if basis is None:
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    else:
        w = basis[2]
        ax.set_xlabel(f"orthographic view from ({w[0]:.2f}, {w[1]:.2f}, {w[2]:.2f}), "
                      "image plane (m)", fontsize=8)
    ax.set_title(f"nsmb replay: {scene.name}", fontsize=10)
    if scene.caption:
        fig.subplots_adjust(bottom=0.3)
        fig.figimage(_text_image(scene.caption, fig.bbox.width, dpi), 0, 0, zorder=1)

    artists = []  # (item index, polygon patch, line artists)
    for i, (_j, v, geo) in enumerate(items):
        xy = geo.polygon if basis is None else np.zeros((3, 2))
        patch = Polygon(xy, closed=True, facecolor=_hex(v.color), edgecolor="k", lw=0.6,
                        alpha=v.opacity, zorder=2)
        ax.add_patch(patch)
        lines = ([ax.plot([], [], "k-", lw=0.8, zorder=3)[0] for _ in geo.lines]
                 if basis is None else [])
        artists.append((i, patch, lines))

    if nc:
        fr_c = [scene.contact_frames(qs[k], poses[k]) for k in range(K)]
        P3 = np.stack([f[0] for f in fr_c])
        N3 = np.stack([f[1] for f in fr_c])
        T3 = np.stack([f[2] for f in fr_c])
        if frames.force_t.shape[1] == 2 * nc:  # spatial: two tangents per contact
            F3 = (frames.force_n[:, :, None] * N3 + frames.force_t[:, 0::2, None] * T3
                  + frames.force_t[:, 1::2, None] * np.cross(N3, T3))
        else:
            F3 = frames.force_n[:, :, None] * N3 + frames.force_t[:, :nc, None] * T3
        fmax = float(np.linalg.norm(F3, axis=2).max())
        fscale = force_scale or (0.4 * size / fmax if fmax > 0 else 1.0)
        P, N, F = to_image(P3), to_image(N3), to_image(F3)
        nlen = 0.15 * size
        qn = ax.quiver(P[0, :, 0], P[0, :, 1], N[0, :, 0] * nlen, N[0, :, 1] * nlen,
                       angles="xy", scale_units="xy", scale=1.0, color=_hex(COLOR_NORMAL),
                       width=0.004, zorder=40)
        qf = ax.quiver(P[0, :, 0], P[0, :, 1], F[0, :, 0] * fscale, F[0, :, 1] * fscale,
                       angles="xy", scale_units="xy", scale=1.0, color=_hex(COLOR_FORCE),
                       width=0.006, zorder=41)
        marks = ax.scatter(P[0, :, 0], P[0, :, 1], s=30, zorder=42, edgecolors="k",
                           linewidths=0.4)
        rings = ax.scatter(P[0, :, 0], P[0, :, 1], s=0, facecolors="none",
                           edgecolors=_hex(COLOR_IMPACT), linewidths=2.0, zorder=43)
    label = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=9)

    def draw(k: int):
        if basis is None:
            for i, patch, lines in artists:
                j, v, ol = items[i]
                T = poses[k, j] @ v.offset
                R, p = T[:2, :2], T[:2, 3]
                patch.set_xy(ol.polygon @ R.T + p)
                for ln, seg in zip(lines, ol.lines, strict=True):
                    xy = seg @ R.T + p
                    ln.set_data(xy[:, 0], xy[:, 1])
        else:
            depth = []
            for i, patch, _ in artists:
                j, v, verts = items[i]
                W = world_verts(k, j, v, verts)
                patch.set_xy(_hull_2d(to_image(W)))
                depth.append(float((W @ basis[2]).mean()))
            for rank, i in enumerate(np.argsort(depth)):  # painter's order: far first
                artists[i][1].set_zorder(2 + rank / len(artists))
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
        with matplotlib.rc_context({"animation.ffmpeg_path": exe or "ffmpeg"}):
            anim.save(str(path), writer=writer, dpi=dpi)
    finally:
        plt.close(fig)
    return K
