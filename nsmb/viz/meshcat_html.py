"""meshcat replay: the scene and its animation as meshcat commands, written offline.

The commands are recorded in-process by :class:`RecordingWindow`, which keeps
the same scene tree as meshcat's zmq server, so :func:`write_html` produces the
self-contained page of ``Visualizer.static_html()`` (bundled ``main.min.js``,
every command inlined as base64 msgpack) without starting a server, a port or a
subprocess. :func:`serve_live` replays the recorded commands into a real
meshcat server on 127.0.0.1 and shuts it down by killing its process (meshcat
0.3.2's ``Visualizer.close()`` is broken).

meshcat is optional (``pip install .[viz]``) and imported lazily; poses and
quaternions come from :mod:`nsmb.viz.transforms`, never from
``meshcat.transformations`` (numpy-2 ``copy=False`` failures).

Scene tree (each folder has a visibility checkbox in the viewer's controls)::

    /meshcat/nsmb                      root: centres the scene (planar: x–y plane, y up)
    /meshcat/nsmb/bodies/<body>/v<i>   the body's trimesh visuals
    /meshcat/nsmb/contacts/normals/<c> unit normals at the contact points
    /meshcat/nsmb/contacts/forces/<c>  mean contact force on body a (shaft + head)
    /meshcat/nsmb/contacts/events/<c>/{stick,slip,impact}   state markers
"""

from __future__ import annotations

import base64
import html as _html
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from nsmb.viz.frames import SLIP, STICK, Frames
from nsmb.viz.replay_data import ReplayData
from nsmb.viz.scene import VisualScene, scene_bounds
from nsmb.viz.transforms import align_z, from_rp, quat_from_matrix, rot_x, translation

INSTALL_HINT = "pip install .[viz]  (or: pip install meshcat)"

from nsmb.viz.style import (  # noqa: E402
    COLOR_FORCE,
    COLOR_IMPACT,
    COLOR_NORMAL,
    COLOR_SLIP,
    COLOR_STICK,
)


class MeshcatMissing(ImportError):
    """meshcat is not installed; the message says what to install."""


def require_meshcat():
    """Import meshcat lazily, or raise :class:`MeshcatMissing` naming the extra to install."""
    try:
        import meshcat  # noqa: F401
        import meshcat.geometry
        import meshcat.visualizer
        import umsgpack  # noqa: F401
    except ImportError as exc:  # pragma: no cover - exercised with a blocked import in tests
        raise MeshcatMissing(f"the HTML replay needs meshcat, which is not installed: "
                             f"{INSTALL_HINT}") from exc
    return meshcat


# ----------------------------------------------------------------------------- window
class _Node(dict):
    __slots__ = ("object", "transform", "properties", "animation")

    def __init__(self):
        super().__init__()
        self.object = None
        self.transform = None
        self.properties = []
        self.animation = None

    def child(self, path: list[str]) -> _Node:
        node = self
        for p in path:
            node = node.setdefault(p, _Node())
        return node

    def walk(self):
        yield self
        for v in self.values():
            yield from v.walk()


class RecordingWindow:
    """A stand-in for ``meshcat.visualizer.ViewerWindow`` that records commands.

    It keeps the scene tree with the semantics of meshcat's zmq server
    (``set_object`` replaces the node's properties, ``delete`` drops a subtree)
    and the packed commands in order, for :func:`write_html` and :func:`serve_live`.
    """

    def __init__(self):
        self.tree = _Node()
        self.commands: list[tuple[bytes, bytes, bytes]] = []

    def send(self, command) -> None:
        import umsgpack

        data = command.lower()
        packed = umsgpack.packb(data)
        kind, path_s = data["type"], data["path"]
        self.commands.append((kind.encode(), path_s.encode(), packed))
        path = [p for p in path_s.split("/") if p]
        node = self.tree.child(path)
        if kind == "set_transform":
            node.transform = packed
        elif kind == "set_object":
            node.object = packed
            node.properties = []
        elif kind == "set_property":
            node.properties.append(packed)
        elif kind == "set_animation":
            node.animation = packed
        elif kind == "delete":
            if path:
                self.tree.child(path[:-1]).pop(path[-1], None)
            else:
                self.tree = _Node()
        else:
            raise ValueError(f"unsupported meshcat command {kind!r}")

    def drawing_commands(self) -> list[bytes]:
        """The scene as meshcat's server replays it: objects, properties, transforms, animation."""
        out = []
        for node in self.tree.walk():
            if node.object is not None:
                out.append(node.object)
            out.extend(node.properties)
            if node.transform is not None:
                out.append(node.transform)
            if node.animation is not None:
                out.append(node.animation)
        return out


def _viewer_js() -> str:
    meshcat = require_meshcat()
    path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    return path.read_text(encoding="utf-8")


def _fetch(packed: bytes) -> str:
    return ('fetch("data:application/octet-binary;base64,' + base64.b64encode(packed).decode()
            + '").then(r => r.arrayBuffer())'
            '.then(b => viewer.handle_command_bytearray(new Uint8Array(b)));\n')


# ----------------------------------------------------------------------------- options
@dataclass
class ReplayOptions:
    """Display options of the meshcat replay.

    ``force_scale`` is metres per newton of the force arrows (``None``: the
    largest mean force is drawn at 40 % of the scene size); ``normal_length`` the
    length of the normal arrows in metres (``None``: 15 % of the scene size);
    normals are shown while the gap is below ``normal_gap`` (``None``: 10 % of the
    scene size). The animation loops ``repetitions`` times.
    """

    force_scale: float | None = None
    normal_length: float | None = None
    show_normals: bool = True
    show_forces: bool = True
    show_events: bool = True
    normal_gap: float | None = None
    background: tuple[float, float, float] = (1.0, 1.0, 1.0)
    repetitions: int = 100000


def _check_positive(name, v):
    if v is not None and (not np.isfinite(v) or v <= 0):
        raise ValueError(f"{name} must be positive, got {v!r}")


# ----------------------------------------------------------------------------- geometry
def _mesh_geometry(mesh):
    require_meshcat()
    from meshcat.geometry import TriangularMeshGeometry, pack_numpy_array

    shaded = mesh.smooth_shaded
    normals = np.asarray(shaded.vertex_normals, dtype=np.float32)

    class _WithNormals(TriangularMeshGeometry):
        def lower(self, object_data):
            out = super().lower(object_data)
            out["data"]["attributes"]["normal"] = pack_numpy_array(normals.T)
            return out

    return _WithNormals(np.asarray(shaded.vertices), np.asarray(shaded.faces))


def _material(color: int, opacity: float = 1.0):
    from meshcat.geometry import MeshLambertMaterial

    return MeshLambertMaterial(color=int(color), opacity=float(opacity))


def _arrow_parts(radius: float):
    """Unit shaft (z ∈ [0, 1]) and a head of height 6 r starting at z = 0, both along +z."""
    import trimesh

    shaft = trimesh.creation.cylinder(radius=radius, height=1.0, sections=16)
    shaft.apply_translation((0.0, 0.0, 0.5))
    head = trimesh.creation.cone(radius=2.5 * radius, height=6.0 * radius, sections=16)
    return shaft, head


def _camera(scene: VisualScene, lo, hi) -> tuple[np.ndarray, float, float]:
    """Camera position (three.js y-up coordinates of /Cameras/default/rotated), fov, size.

    Planar scenes get a narrow field of view from far away (nearly orthographic,
    so the extruded shapes show no side faces); the aspect ratio still follows
    the window, which an orthographic camera in meshcat 0.3.2 would not.
    """
    ext = hi - lo
    if scene.planar:
        fov = 12.0
        half = 0.5 * max(ext[0], ext[1], 1e-3)
        d = 1.6 * half / np.tan(np.radians(fov) / 2)
        # meshcat world (0, -d, 0) -> three.js [x, z, -y]
        return np.array([0.0, 0.0, d]), fov, 2 * half
    fov = 50.0
    half = 0.5 * max(float(np.linalg.norm(ext)), 1e-3)
    d = 1.3 * half / np.tan(np.radians(fov) / 2)
    w = np.asarray(scene.camera_dir or (1.0, -1.4, 0.8), dtype=np.float64)
    w = w / np.linalg.norm(w) * d
    return np.array([w[0], w[2], -w[1]]), fov, 2 * half


# ----------------------------------------------------------------------------- build
@dataclass
class BuiltReplay:
    """What :func:`build_replay` recorded: the window, frame count and display scales."""

    window: RecordingWindow
    n_frames: int
    force_scale: float
    normal_length: float
    size: float


def _anim_pose(fr, T: np.ndarray) -> None:
    q = quat_from_matrix(T)
    fr.set_property("position", "vector3", T[:3, 3].tolist())
    fr.set_property("quaternion", "quaternion", [q[1], q[2], q[3], q[0]])


def build_replay(scene: VisualScene, data: ReplayData, frames: Frames,
                 options: ReplayOptions | None = None) -> BuiltReplay:
    """Record the meshcat scene and animation of ``data`` sampled at ``frames``.

    Raises
    ------
    MeshcatMissing
        If meshcat is not installed.
    ValueError
        If the scene does not match the trajectory (contacts, coordinates).
    """
    opts = options or ReplayOptions()
    _check_positive("force_scale", opts.force_scale)
    _check_positive("normal_length", opts.normal_length)
    _check_positive("normal_gap", opts.normal_gap)
    if int(opts.repetitions) < 1:
        raise ValueError(f"repetitions must be >= 1, got {opts.repetitions!r}")
    require_meshcat()
    from meshcat.animation import Animation
    from meshcat.geometry import PerspectiveCamera
    from meshcat.visualizer import Visualizer

    scene.check(data.q.shape[1])
    nc = scene.n_contacts
    if nc != data.n_contacts:
        raise ValueError(f"scene {scene.name!r} has {nc} contacts but the trajectory has "
                         f"{data.n_contacts}")
    window = RecordingWindow()
    vis = Visualizer(window=window)
    K = frames.n_frames
    qs = data.q[frames.index]
    poses = np.stack([scene.poses(q) for q in qs]) if scene.bodies else np.zeros((K, 0, 4, 4))
    lo, hi = scene_bounds(scene, poses)
    center = 0.5 * (lo + hi)
    cam, fov, size = _camera(scene, lo, hi)
    dist = float(np.linalg.norm(cam))

    # viewer setup: background, grid, camera (three.js y-up coordinates, meshcat#133)
    vis["/Background"].set_property("top_color", list(opts.background))
    vis["/Background"].set_property("bottom_color", list(opts.background))
    vis["/Grid"].set_property("visible", False)  # meshcat's grid is at z = 0, not at the floor
    vis["/Axes"].set_property("visible", False)
    camera = vis["/Cameras/default/rotated/<object>"]
    camera.set_object(PerspectiveCamera(fov=fov, aspect=4 / 3, near=dist / 100, far=dist * 100))
    camera.set_property("position", cam.tolist())
    root_T = (rot_x(np.pi / 2) if scene.planar else np.eye(4)) @ translation(-center)
    root = vis["nsmb"]
    root.set_transform(root_T)

    for j, body in enumerate(scene.bodies):
        node = root["bodies"][body.name]
        for i, v in enumerate(body.visuals):
            node[f"v{i}"].set_object(_mesh_geometry(v.shape.mesh()), _material(v.color, v.opacity))
            node[f"v{i}"].set_transform(v.offset)
        node.set_transform(poses[0, j])

    anim = Animation(default_framerate=frames.fps)
    for k in range(K):
        with anim.at_frame(vis, k) as fr:
            for j, body in enumerate(scene.bodies):
                _anim_pose(fr["nsmb"]["bodies"][body.name], poses[k, j])

    fmax = 0.0
    nlen = opts.normal_length or 0.15 * size
    fscale = opts.force_scale or 0.0
    if nc:
        frames_c = [scene.contact_frames(qs[k], poses[k]) for k in range(K)]
        P = np.stack([f[0] for f in frames_c])
        N = np.stack([f[1] for f in frames_c])
        Tg = np.stack([f[2] for f in frames_c])
        if frames.force_t.shape[1] == 2 * nc:
            T2 = np.cross(N, Tg)
            F = (frames.force_n[:, :, None] * N + frames.force_t[:, 0::2, None] * Tg
                 + frames.force_t[:, 1::2, None] * T2)
        else:
            F = frames.force_n[:, :, None] * N + frames.force_t[:, :, None] * Tg
        fmag = np.linalg.norm(F, axis=2)
        fmax = float(fmag.max()) if fmag.size else 0.0
        if opts.force_scale is None:
            fscale = 0.4 * size / fmax if fmax > 0 else 1.0
        radius = 0.012 * size
        gap_max = opts.normal_gap or 0.1 * size
        if data.n_steps:
            gaps = data.gap[np.clip(frames.index - 1, 0, data.n_steps - 1)]
        else:
            gaps = np.zeros((K, nc))
        if scene.planar:  # draw the contact glyphs in front of the extruded bodies
            P = P + np.array([0.0, 0.0, _front_z(scene) + 3.0 * radius])
        shaft, head = _arrow_parts(radius)
        contacts = root["contacts"]
        for cname in scene.contact_names:
            if opts.show_normals:
                nn = contacts["normals"][cname]
                nn["shaft"].set_object(_mesh_geometry(shaft), _material(COLOR_NORMAL))
                nn["head"].set_object(_mesh_geometry(head), _material(COLOR_NORMAL))
            if opts.show_forces:
                ff = contacts["forces"][cname]
                ff["shaft"].set_object(_mesh_geometry(shaft), _material(COLOR_FORCE))
                ff["head"].set_object(_mesh_geometry(head), _material(COLOR_FORCE))
            if opts.show_events:
                import trimesh

                ee = contacts["events"][cname]
                for tag, col, r, op in (("stick", COLOR_STICK, 2.2, 1.0),
                                        ("slip", COLOR_SLIP, 2.2, 1.0),
                                        ("impact", COLOR_IMPACT, 5.0, 0.5)):
                    ee[tag].set_object(
                        _mesh_geometry(trimesh.creation.icosphere(2, radius=r * radius)),
                        _material(col, op))
                    ee[tag].set_property("visible", False)
        for k in range(K):
            with anim.at_frame(vis, k) as fr:
                fc = fr["nsmb"]["contacts"]
                for c, cname in enumerate(scene.contact_names):
                    p = P[k, c]
                    if opts.show_normals:
                        R = align_z(N[k, c])
                        _set_arrow(fc["normals"][cname], p, R, nlen, 6.0 * radius,
                                   bool(gaps[k, c] <= gap_max))
                    if opts.show_forces:
                        mag = fmag[k, c]
                        R = align_z(F[k, c])
                        shown = mag * fscale > 0.5 * radius
                        # the force on body a acts at the contact point, pointing away from b
                        _set_arrow(fc["forces"][cname], p, R, max(mag * fscale, 1e-6),
                                   6.0 * radius, bool(shown))
                    if opts.show_events:
                        ev = fc["events"][cname]
                        st = int(frames.state[k, c])
                        for tag, on in (("stick", st == STICK), ("slip", st == SLIP),
                                        ("impact", bool(frames.impact[k, c]))):
                            ev[tag].set_property("position", "vector3", p.tolist())
                            ev[tag].set_property("visible", "boolean", bool(on))
    vis.set_animation(anim, play=True, repetitions=int(opts.repetitions))
    return BuiltReplay(window=window, n_frames=K, force_scale=fscale, normal_length=nlen,
                       size=size)


def _front_z(scene: VisualScene) -> float:
    """Largest z reached by any visual of a planar scene (its front face)."""
    z = 0.0
    for body in scene.bodies:
        for v in body.visuals:
            b = v.shape.bounds()
            z = max(z, float(b[1, 2] + v.offset[2, 3]))
    return z


def _set_arrow(fr, p, R, length, head_len, visible: bool) -> None:
    """Animate an arrow of ``length`` from ``p`` along ``R``'s z axis (shaft scaled, head moved)."""
    q = quat_from_matrix(from_rp(R, p))
    qv = [q[1], q[2], q[3], q[0]]
    shaft_len = max(length - head_len, 1e-6)
    fr["shaft"].set_property("position", "vector3", p.tolist())
    fr["shaft"].set_property("quaternion", "quaternion", qv)
    fr["shaft"].set_property("scale", "vector3", [1.0, 1.0, shaft_len])
    fr["shaft"].set_property("visible", "boolean", visible)
    fr["head"].set_property("position", "vector3", (p + R[:, 2] * shaft_len).tolist())
    fr["head"].set_property("quaternion", "quaternion", qv)
    fr["head"].set_property("visible", "boolean", visible)


# ----------------------------------------------------------------------------- html
_LEGEND = """
<div id="nsmb-legend" style="position:fixed;left:8px;bottom:8px;font:12px sans-serif;
 background:rgba(255,255,255,0.85);padding:6px 8px;border-radius:4px;color:#222;z-index:10">
 <b>{title}</b> <span id="nsmb-time"></span><br>
 {caption}
 {keys}
 {info}
</div>
<script>
(function() {{
  var t0 = {t0}, speed = {speed};
  var el = document.getElementById("nsmb-time");
  function tick() {{  // on animation frames, in step with the rendering
    var a = viewer.animator && viewer.animator.actions;
    if (a && a.length) {{ el.textContent = "t = " + (t0 + a[0].time * speed).toFixed(3) + " s"; }}
    requestAnimationFrame(tick);
  }}
  requestAnimationFrame(tick);
}})();
</script>
<script type="application/json" id="nsmb-replay-info">{meta}</script>
"""

_CONTACT_KEYS = """<span style="color:#{cn:06x}">&#9632;</span> contact normal &nbsp;
 <span style="color:#{cf:06x}">&#9632;</span> contact force ({fscale}) &nbsp;
 <span style="color:#{cs:06x}">&#9679;</span> stick &nbsp;
 <span style="color:#{cl:06x}">&#9679;</span> slip &nbsp;
 <span style="color:#{ci:06x}">&#9679;</span> impact<br>
 <span style="color:#666">toggle: Open Controls &rarr; meshcat &rarr; nsmb &rarr; contacts</span>
"""


def render_html(built: BuiltReplay, scene: VisualScene, data: ReplayData, frames: Frames) -> str:
    """The self-contained HTML page (viewer bundle + recorded commands + legend)."""
    commands = "".join(_fetch(c) for c in built.window.drawing_commands())
    n_ev = {}
    for ev in data.events:
        if isinstance(ev, dict):
            kind = str(ev.get("kind", ev.get("type", "event")))
            n_ev[kind] = n_ev.get(kind, 0) + 1
    info = ", ".join(f"{v} {k}" for k, v in sorted(n_ev.items()))
    info = f"events: {_html.escape(info)}<br>" if info else ""
    meta = {"scene": scene.name, "caption": scene.caption, "n_frames": frames.n_frames,
            "fps": frames.fps,
            "speed": frames.speed, "t0": float(frames.times[0]),
            "t1": float(frames.times[-1]), "force_scale_m_per_N": built.force_scale,
            "contacts": list(scene.contact_names), "events": n_ev}
    keys = (_CONTACT_KEYS.format(cn=COLOR_NORMAL, cf=COLOR_FORCE, cs=COLOR_STICK,
                                 cl=COLOR_SLIP, ci=COLOR_IMPACT,
                                 fscale=f"{built.force_scale:.3g} m/N")
            if scene.n_contacts else "no contacts in this scene<br>")
    legend = _LEGEND.format(
        title=_html.escape(f"nsmb replay: {scene.name}"), keys=keys, info=info,
        t0=float(frames.times[0]),
        caption=(f'<span style="display:inline-block;max-width:70vw">'
                 f'{_html.escape(scene.caption)}</span><br>' if scene.caption else ""),
        speed=frames.speed, meta=json.dumps(meta).replace("</", "<\\/"))
    return ("<!DOCTYPE html>\n<html>\n<head><meta charset=utf-8>"
            f"<title>{_html.escape('nsmb replay: ' + scene.name)}</title>\n"
            "<style>body {margin: 0;} #meshcat-pane {width: 100vw; height: 100vh; "
            "overflow: hidden;}</style></head>\n<body>\n<div id=\"meshcat-pane\"></div>\n"
            f"<script>\n{_viewer_js()}\n</script>\n<script>\n"
            "var viewer = new MeshCat.Viewer(document.getElementById(\"meshcat-pane\"));\n"
            f"{commands}</script>\n{legend}\n</body>\n</html>\n")


def write_html(path: str | Path, scene: VisualScene, data: ReplayData, frames: Frames,
               options: ReplayOptions | None = None) -> BuiltReplay:
    """Build the replay and write it to ``path`` as one self-contained HTML file."""
    built = build_replay(scene, data, frames, options)
    Path(path).write_text(render_html(built, scene, data, frames), encoding="utf-8")
    return built


def serve_live(built: BuiltReplay, seconds: float | None = None, out=None) -> int:
    """Serve the recorded scene from meshcat's server on 127.0.0.1 until ``seconds`` pass.

    ``seconds=None`` waits for Ctrl-C. The server process is killed and reaped on
    the way out (``Visualizer.close()`` is broken in meshcat 0.3.2). Returns the
    server's pid (for callers that check it is gone).
    """
    import sys

    require_meshcat()
    from meshcat.visualizer import Visualizer

    out = out or sys.stdout
    vis = Visualizer()  # starts meshcat's zmq/tornado server, bound to 127.0.0.1
    proc = vis.window.server_proc
    try:
        sock = vis.window.zmq_socket
        for frame in built.window.commands:
            sock.send_multipart(list(frame))
            sock.recv()
        print(f"nsmb replay: serving {vis.url()} (server pid {proc.pid}); "
              + ("Ctrl-C to stop" if seconds is None else f"for {seconds:g} s"),
              file=out, flush=True)
        t_end = None if seconds is None else time.monotonic() + seconds
        while t_end is None or time.monotonic() < t_end:
            time.sleep(0.1 if t_end is None else max(0.0, min(0.1, t_end - time.monotonic())))
    except KeyboardInterrupt:
        pass
    finally:
        proc.kill()
        proc.wait()
        vis.window.zmq_socket.close(linger=0)
        print(f"nsmb replay: server pid {proc.pid} stopped", file=out, flush=True)
    return proc.pid


__all__ = ["BuiltReplay", "INSTALL_HINT", "MeshcatMissing", "RecordingWindow", "ReplayOptions",
           "build_replay", "render_html", "require_meshcat", "serve_live",
           "write_html"]
