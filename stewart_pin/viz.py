"""Browser visualisation of a platform on meshcat: poses, real-time animations, static HTML.

The scene is the platform's Pinocchio visual model (:attr:`StewartPlatform.visual_model`: base
plate, per leg the universal-joint cross, the barrel and the rod as separate bodies so the stroke
is visible, the disc, the payload and the joint housings), drawn by Pinocchio's
``MeshcatVisualizer`` in a meshcat viewer. Frames are those of :mod:`stewart_pin.geometry`: the
world frame has its origin at the centre of the base joint centres ``B_i`` and ``z`` up (meshcat
draws z up as well); a pose is the platform frame's displacement from neutral.

- :class:`Viewer` (Python and notebooks): :meth:`Viewer.show` a pose, :meth:`Viewer.animate` a
  :class:`~stewart_pin.trajectory.Trajectory` at real time (a meshcat animation decimated to
  ``fps`` frames per second), optionally colouring each leg's barrel by its actuator force,
  cap-end chamber pressure or valve command; a leg turns red at every frame where the
  evaluation flags one of its samples (stroke, joint angle, command saturation, pressure limits),
  and a red banner appears while any limit is exceeded. :meth:`Viewer.static_html` gives one
  self-contained HTML file (meshcat's JavaScript inlined) that opens without a server or network.
- :class:`MeshcatServer`: meshcat's own server (ZeroMQ + HTTP/WebSocket, bound to 127.0.0.1
  only) run in a background thread of this process; it serves meshcat's bundled JavaScript, so
  nothing is fetched from the network.
- :func:`check_pose`: whether a pose can be shown, and if not why (non-finite, wrong shape, a
  leg outside the cylinder's length range, a joint beyond its angle limit). A bad pose is never
  raised to the user by :meth:`Viewer.show`: the scene stays at the last good pose, the legs at
  fault turn red and a red panel in the view gives the reason.
- :func:`run_view` and :func:`add_view_arguments`: the ``stewart-pin view`` command (poses at the
  command line in mm and deg).

The text panels (pose, legend, findings, errors) are drawn into PNG textures and attached to
the camera, so they stay in view when the scene is orbited and are part of the static HTML.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import functools
import io
import math
import re
import socket
import sys
import threading
import webbrowser
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from stewart_pin.design import Design
from stewart_pin.errors import InputError, ShapeError, StewartError
from stewart_pin.model import StewartPlatform
from stewart_pin.trajectory import NAMED_MOTIONS, Trajectory

__all__ = [
    "COLOUR_BY",
    "MOTIONS",
    "ViewerError",
    "PoseCheck",
    "ColourScale",
    "AnimationSummary",
    "MeshcatServer",
    "Viewer",
    "check_pose",
    "show",
    "motion_trajectory",
    "run_view",
    "add_view_arguments",
    "command_view",
]

COLOUR_BY = ("force", "pressure", "command")
"""Quantities the legs can be coloured by: actuator force [N], cap-end (bottom) chamber pressure
[bar] and valve command [V]."""

MOTIONS = NAMED_MOTIONS
"""Motions :func:`run_view` knows: the six basic motions and ``combined`` (all six DOF at once,
phase-synchronised)."""

DEFAULT_FPS = 30.0
"""Animation frame rate [frames/s]: the trajectory is resampled to this rate, played at real time."""

_ROOT = "stewart"  # meshcat node of the platform: /meshcat/stewart/visuals/<geometry name>
_HUD = "/Cameras/default/rotated/<object>/stewart_hud"  # panels attached to the camera
_FOV_DEG = 75.0  # meshcat's default vertical field of view [deg]
_HUD_DEPTH = 0.5  # panels' distance in front of the camera [m]
_RED = (0.85, 0.08, 0.08)
_PANEL_PX = 1200  # panel texture width [px]

_UNITS_EDGE = "x y z [mm], roll pitch yaw [deg]"


class ViewerError(StewartError, RuntimeError):
    """The viewer cannot start or reach its meshcat server (the message says which address)."""


# ------------------------------------------------------------------------------------------------
# pose checks
# ------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PoseCheck:
    """Whether a pose can be shown, and why not.

    Attributes:
        ok: True when the pose is finite, every leg is within the cylinder's length range and every
            joint within its angle limit.
        pose: the pose ``(6,)`` (x, y, z [m], roll, pitch, yaw [rad]; displacement from neutral,
            position in the world frame, orientation ``R = Rx Ry Rz``), or None if it was not a
            6-vector of numbers.
        message: "" when ``ok``; otherwise one line per problem, each naming the value, the allowed
            range and the unit.
        problems: the problems, one string each.
        bad_legs: the legs at fault, numbered 1..6.
        leg_lengths: ``(6,)`` joint-centre distances ``B_i T_i`` [m] when they could be computed.
    """

    ok: bool
    pose: np.ndarray | None
    message: str = ""
    problems: tuple[str, ...] = ()
    bad_legs: tuple[int, ...] = ()
    leg_lengths: np.ndarray | None = None


def _format_pose(pose: np.ndarray) -> str:
    p = np.asarray(pose, dtype=float)
    lin = ", ".join(f"{v * 1e3:.1f}" for v in p[:3])
    ang = ", ".join(f"{math.degrees(v):.2f}" for v in p[3:])
    return f"x, y, z = {lin} mm; roll, pitch, yaw = {ang} deg"


def check_pose(platform: StewartPlatform, pose: Any) -> PoseCheck:
    """Check that ``pose`` can be shown; never raises for a bad pose.

    Args:
        platform: the platform.
        pose: ``(6,)`` x, y, z [m], roll, pitch, yaw [rad]: the platform frame's displacement
            from neutral (position in the world frame, orientation ``R = Rx Ry Rz``).

    Returns:
        A :class:`PoseCheck`; ``message`` names each problem: a non-numeric, wrongly shaped or
        non-finite pose, a leg of (near) zero length, a leg outside the cylinder's length range
        ``[min_length, max_length]`` [mm], a universal or spherical joint over its angle limit [deg].
    """
    try:
        p = np.asarray(pose, dtype=float)
    except (TypeError, ValueError):
        msg = f"pose must be 6 numbers (x, y, z [m], roll, pitch, yaw [rad]), got {pose!r}"
        return PoseCheck(False, None, msg, (msg,))
    if p.shape != (6,):
        msg = f"pose must have shape (6,) (x, y, z [m], roll, pitch, yaw [rad]), got shape {p.shape}"
        return PoseCheck(False, None, msg, (msg,))
    names = ("x", "y", "z", "roll", "pitch", "yaw")
    bad = [f"{n} = {v}" for n, v in zip(names, p, strict=True) if not math.isfinite(v)]
    if bad:
        msg = f"pose must be finite; got {', '.join(bad)}"
        return PoseCheck(False, p, msg, (msg,))
    try:
        ik = platform.inverse_kinematics(p)
        lengths = np.asarray(ik.leg_lengths, dtype=float)
        base_angles = np.asarray(ik.base_joint_angles, dtype=float)
        plat_angles = np.asarray(ik.platform_joint_angles, dtype=float)
    except StewartError as exc:
        msg = f"pose {_format_pose(p)} cannot be reached: {exc}"
        return PoseCheck(False, p, msg, (msg,))
    cyl, lim = platform.design.cylinder, platform.design.joint_limits
    lo, hi = float(cyl.min_length), float(cyl.max_length)
    problems: list[str] = []
    legs: set[int] = set()
    outside = [i for i in range(6) if not lo <= lengths[i] <= hi]
    if outside:
        listed = ", ".join(f"leg {i + 1} {lengths[i] * 1e3:.1f} mm" for i in outside)
        problems.append(f"leg length outside the cylinder's range {lo * 1e3:.1f} to {hi * 1e3:.1f} mm: {listed}")
        legs.update(i + 1 for i in outside)
    for kind, angles, limit in (("universal", base_angles, lim.universal), ("spherical", plat_angles, lim.spherical)):
        over = [i for i in range(6) if not angles[i] <= limit]
        if over:
            listed = ", ".join(f"leg {i + 1} {math.degrees(angles[i]):.1f} deg" for i in over)
            problems.append(f"{kind} joint angle over its limit of {math.degrees(limit):.1f} deg: {listed}")
            legs.update(i + 1 for i in over)
    if problems:
        head = f"pose {_format_pose(p)} is unreachable:"
        return PoseCheck(False, p, "\n".join([head, *("  " + s for s in problems)]), tuple(problems),
                         tuple(sorted(legs)), lengths)
    return PoseCheck(True, p, leg_lengths=lengths)


# ------------------------------------------------------------------------------------------------
# colours
# ------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ColourScale:
    """How a quantity maps to the viridis colour map on the legs' barrels.

    Attributes:
        quantity: one of :data:`COLOUR_BY`.
        label: what it is, in words.
        unit: the display unit (``N``, ``bar``, ``V``).
        lo: value at the bottom of the map, in ``unit``.
        hi: value at the top of the map, in ``unit`` (values beyond the range saturate).
        factor: display value = SI value * ``factor``.
    """

    quantity: str
    label: str
    unit: str
    lo: float
    hi: float
    factor: float = 1.0

    def rgb(self, si_values: np.ndarray) -> np.ndarray:
        """``(..., 3)`` RGB in [0, 1] for SI values ``(...)``."""
        from matplotlib import colormaps

        t = (np.asarray(si_values, dtype=float) * self.factor - self.lo) / (self.hi - self.lo)
        return np.asarray(colormaps["viridis"](np.clip(t, 0.0, 1.0)))[..., :3]

    def describe(self) -> str:
        """One line: the quantity, its range and unit."""
        return f"leg barrels coloured by {self.label}: {self.lo:.4g} to {self.hi:.4g} {self.unit} (viridis)"


def _colour_scale(quantity: str, design: Design, values: np.ndarray) -> ColourScale:
    if quantity == "force":
        lo, hi = float(np.min(values)), float(np.max(values))
        if hi - lo < 1.0:
            lo, hi = lo - 0.5, hi + 0.5
        return ColourScale("force", "actuator force", "N", lo, hi)
    if quantity == "pressure":
        bar = 1.0e-5
        return ColourScale("pressure", "cap-end chamber pressure", "bar", design.supply.return_pressure * bar,
                           design.supply.supply_pressure * bar, bar)
    e_max = float(design.valve.max_command)
    return ColourScale("command", "valve command", "V", -e_max, e_max)


def _check_colour_by(colour_by: str | None) -> str | None:
    if colour_by is None:
        return None
    if colour_by not in COLOUR_BY:
        raise InputError(f"colour_by must be one of {', '.join(COLOUR_BY)} (or None), got {colour_by!r}")
    return colour_by


def _quantity(evaluation: Any, quantity: str) -> np.ndarray:
    if quantity == "force":
        return np.asarray(evaluation.actuator_forces, dtype=float)
    if quantity == "pressure":
        return np.asarray(evaluation.p_bottom, dtype=float)
    return np.asarray(evaluation.command, dtype=float)


def _flags(evaluation: Any) -> tuple[np.ndarray, np.ndarray]:
    """Per-sample flags: ``(n, 6)`` legs beyond a limit, ``(n,)`` near-singular platform samples."""
    design = evaluation.design
    cyl, lim = design.cylinder, design.joint_limits
    lengths = np.asarray(evaluation.leg_lengths, dtype=float)
    legs = (lengths < cyl.min_length) | (lengths > cyl.max_length)
    legs |= np.asarray(evaluation.base_joint_angles) > lim.universal
    legs |= np.asarray(evaluation.platform_joint_angles) > lim.spherical
    legs |= ~np.asarray(evaluation.hydraulics.feasible, dtype=bool)
    platform = np.asarray(evaluation.dynamics.statics_condition, dtype=float) > evaluation.max_condition
    return legs, platform.reshape(-1)


# ------------------------------------------------------------------------------------------------
# text panels (PNG textures on planes attached to the camera)
# ------------------------------------------------------------------------------------------------


def _font(size: int) -> Any:
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except (TypeError, OSError):  # Pillow without FreeType: the fixed bitmap font
        return ImageFont.load_default()


def _wrap_px(draw: Any, text: str, font: Any, width: float) -> list[str]:
    """Greedy word wrap of ``text`` to ``width`` pixels (continuation lines indented)."""
    words, lines, line = text.split(), [], ""
    for word in words:
        trial = f"{line} {word}" if line else word
        if line and draw.textlength(trial, font=font) > width:
            lines.append(line)
            line = "    " + word
        else:
            line = trial
    return [*lines, line] if line else lines or [""]


def _panel_png(lines: Sequence[str], *, scale: ColourScale | None = None, alert: bool = False) -> tuple[bytes, float]:
    """A text panel (lines wrapped to its width, then an optional colour bar) as PNG bytes and
    its aspect ratio (height / width)."""
    from PIL import Image, ImageDraw

    font_px, pad = 28, 16
    step = int(font_px * 1.25)
    font = _font(font_px)
    measure = ImageDraw.Draw(Image.new("RGBA", (1, 1)))
    wrapped = [w for line in lines for w in _wrap_px(measure, line, font, _PANEL_PX - 2 * pad)]
    bar_h = 30
    height = 2 * pad + step * len(wrapped) + (bar_h + step + 8 if scale is not None else 0)
    bg = (*(int(255 * c) for c in _RED), 220) if alert else (255, 255, 255, 215)
    fg = (255, 255, 255, 255) if alert else (20, 24, 30, 255)
    image = Image.new("RGBA", (_PANEL_PX, height), bg)
    draw = ImageDraw.Draw(image)
    y = pad
    for line in wrapped:
        draw.text((pad, y), line, fill=fg, font=font)
        y += step
    if scale is not None:
        y += 4
        x0, x1 = pad, _PANEL_PX - pad
        t = np.linspace(0.0, 1.0, x1 - x0)
        colours = scale.rgb((scale.lo + t * (scale.hi - scale.lo)) / scale.factor)
        for k, c in enumerate(colours):
            draw.line([(x0 + k, y), (x0 + k, y + bar_h)], fill=(*(int(255 * v) for v in c), 255))
        y += bar_h + 4
        for frac, value in ((0.0, scale.lo), (0.5, 0.5 * (scale.lo + scale.hi)), (1.0, scale.hi)):
            text = f"{value:.4g} {scale.unit}"
            x = x0 + frac * (x1 - x0 - draw.textlength(text, font=font))
            draw.text((x, y), text, fill=fg, font=font)
    out = io.BytesIO()
    image.save(out, format="PNG")
    return out.getvalue(), height / _PANEL_PX


def _hud_height() -> float:
    """Height of the camera's view at the panels' depth [m]."""
    return 2.0 * _HUD_DEPTH * math.tan(math.radians(_FOV_DEG) / 2.0)


# ------------------------------------------------------------------------------------------------
# the server
# ------------------------------------------------------------------------------------------------


def _free_port(preferred: int | None, default: int) -> int:
    """``preferred`` (0 = any free port) or the first free port from ``default`` up, on 127.0.0.1."""
    candidates = [0] if preferred == 0 else [preferred] if preferred is not None else range(default, default + 200)
    for port in candidates:
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as the servers do: TIME_WAIT is free
            try:
                s.bind(("127.0.0.1", port))
            except OSError:
                continue
            return int(s.getsockname()[1])
    if preferred not in (None, 0):
        raise ViewerError(f"port {preferred} on 127.0.0.1 is in use; choose another (or 0 for any free port)")
    raise ViewerError(f"no free port on 127.0.0.1 from {default} to {default + 199}")


class MeshcatServer:
    """meshcat's server (ZeroMQ commands in, HTTP + WebSocket out) in a background thread.

    Both sockets bind 127.0.0.1 only. The HTTP side serves meshcat's bundled viewer at
    :attr:`web_url` (``http://127.0.0.1:<port>/static/``), which needs no network. Use as a
    context manager or call :meth:`close`.

    Args:
        zmq_port: ZeroMQ port; None: the first free one from 6000 (meshcat's default), 0: any.
        http_port: HTTP port; None: the first free one from 7000 (meshcat's default), 0: any.
    """

    def __init__(self, zmq_port: int | None = None, http_port: int | None = None):
        self.zmq_url = f"tcp://127.0.0.1:{_free_port(zmq_port, 6000)}"
        self.http_port = _free_port(http_port, 7000)
        self.web_url = f"http://127.0.0.1:{self.http_port}/static/"
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self._bridge: Any = None
        self._thread = threading.Thread(target=self._serve, name="meshcat-server", daemon=True)
        self._thread.start()
        self._ready.wait(30.0)
        if self._error is not None or self._bridge is None:
            raise ViewerError(f"the meshcat server could not start on {self.zmq_url} / {self.web_url}: {self._error}")

    def _serve(self) -> None:
        loop = asyncio.new_event_loop()
        asyncio.set_event_loop(loop)
        try:
            bridge = _quiet_bridge()(zmq_url=self.zmq_url, host="127.0.0.1", port=self.http_port)
        except Exception as exc:  # reported by __init__
            self._error = exc
            self._ready.set()
            loop.close()
            return
        self._bridge = bridge
        self._ready.set()
        try:
            bridge.run()
        finally:
            with contextlib.suppress(Exception):
                bridge.ioloop.close(all_fds=True)
            with contextlib.suppress(Exception):
                bridge.zmq_socket.close(linger=0)

    @property
    def alive(self) -> bool:
        """Whether the server thread is running."""
        return self._thread.is_alive()

    def close(self) -> None:
        """Stop the server and free its ports (idempotent)."""
        bridge = self._bridge
        if bridge is not None and self._thread.is_alive():
            bridge.ioloop.add_callback(bridge.ioloop.stop)
            self._thread.join(10.0)

    def __enter__(self) -> MeshcatServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"MeshcatServer(web_url={self.web_url!r}, zmq_url={self.zmq_url!r}, alive={self.alive})"


def _import_meshcat() -> Any:
    """``import meshcat`` (its server module imports pyzmq's deprecated event-loop module: quiet)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        import meshcat
        import meshcat.servers.zmqserver  # noqa: F401
    return meshcat


def _quiet_bridge():
    """meshcat's bridge, without its per-connection prints on stderr."""
    import tornado.web

    _import_meshcat()
    from meshcat.servers.tree import walk
    from meshcat.servers.zmqserver import VIEWER_HTML, VIEWER_ROOT, StaticFileHandlerNoCache, ZMQWebSocketBridge
    from meshcat.servers.zmqserver import WebSocketHandler as _Handler

    class QuietHandler(_Handler):
        def open(self) -> None:
            self.bridge.websocket_pool.add(self)
            self.bridge.send_scene(self)

        def on_close(self) -> None:
            self.bridge.websocket_pool.discard(self)

    class QuietBridge(ZMQWebSocketBridge):
        def make_app(self):
            return tornado.web.Application([
                (r"/static/(.*)", StaticFileHandlerNoCache, {"path": VIEWER_ROOT, "default_filename": VIEWER_HTML}),
                (r"/", QuietHandler, {"bridge": self}),
            ])

        def send_scene(self, websocket) -> None:
            # A page that connects late gets the scene, then the animations: an animation binds
            # to the objects that exist when it arrives.
            nodes = list(walk(self.tree))
            for node in nodes:
                if node.object is not None:
                    websocket.write_message(node.object, binary=True)
                for prop in node.properties:
                    websocket.write_message(prop, binary=True)
                if node.transform is not None:
                    websocket.write_message(node.transform, binary=True)
            for node in nodes:
                if node.animation is not None:
                    websocket.write_message(node.animation, binary=True)

    return QuietBridge


def _probe(zmq_url: str, timeout_ms: int = 3000) -> str:
    """The web URL a meshcat server at ``zmq_url`` reports; ViewerError if none answers."""
    import zmq

    ctx = zmq.Context.instance()
    sock = ctx.socket(zmq.REQ)
    sock.setsockopt(zmq.LINGER, 0)
    sock.setsockopt(zmq.RCVTIMEO, timeout_ms)
    sock.setsockopt(zmq.SNDTIMEO, timeout_ms)
    try:
        sock.connect(zmq_url)
        sock.send(b"url")
        return sock.recv().decode("utf-8")
    except zmq.ZMQError as exc:
        raise ViewerError(f"no meshcat server answers at {zmq_url} within {timeout_ms / 1e3:g} s ({exc})") from None
    finally:
        sock.close(linger=0)


# ------------------------------------------------------------------------------------------------
# the viewer
# ------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class AnimationSummary:
    """What :meth:`Viewer.animate` put in the scene.

    Attributes:
        name: the trajectory's name.
        frames: number of animation frames.
        fps: frame rate [frames/s]; frame ``k`` is at ``t0 + k / fps`` (the last one at the end time).
        duration: the trajectory's duration [s] (the animation plays it at real time).
        frame_times: ``(frames,)`` trajectory time of each frame [s].
        scale: the :class:`ColourScale` of the barrels, or None (default colours).
        flagged: ``(frames, 6)`` True where a leg is beyond a limit at some sample nearest that frame.
        platform_flagged: ``(frames,)`` True where the platform is near-singular.
        findings: the evaluation's findings (:class:`~stewart_pin.evaluate.Finding`).
        evaluation: the :class:`~stewart_pin.evaluate.Evaluation` used.
    """

    name: str
    frames: int
    fps: float
    duration: float
    frame_times: np.ndarray
    scale: ColourScale | None
    flagged: np.ndarray
    platform_flagged: np.ndarray
    findings: list = field(default_factory=list)
    evaluation: Any = None

    def summary(self) -> str:
        """A few lines: frames, colour range and unit, findings."""
        lines = [f"{self.name}: {self.frames} frames at {self.fps:g} fps over {self.duration:.3f} s (real time)"]
        if self.scale is not None:
            lines.append("  " + self.scale.describe())
        if self.findings:
            lines.append(f"  {len(self.findings)} finding(s); the leg turns red while it is beyond a limit:")
            lines += [f"    - {f}" for f in self.findings]
        else:
            lines.append("  feasible: no limit exceeded")
        return "\n".join(lines)


def _server_call(method: Callable[..., Any]) -> Callable[..., Any]:
    """Viewer methods that talk to the server: ViewerError when closed or when it stops answering."""

    @functools.wraps(method)
    def call(self: Viewer, *args: Any, **kwargs: Any) -> Any:
        import zmq

        if self._closed:
            raise ViewerError("this viewer is closed; start a new Viewer")
        try:
            return method(self, *args, **kwargs)
        except zmq.ZMQError as exc:
            raise ViewerError(f"the meshcat server at {self.zmq_url} stopped answering ({exc})") from None

    return call


class Viewer:
    """A meshcat view of a platform, for scripts and notebooks.

    Args:
        platform: a :class:`~stewart_pin.model.StewartPlatform` (or a
            :class:`~stewart_pin.design.Design`, for which one is built).
        zmq_url: address of a running meshcat server (``tcp://127.0.0.1:6000``); None starts a
            :class:`MeshcatServer` owned by this viewer (closed by :meth:`close`).
        open: open :attr:`url` in the default web browser.
        zmq_port, http_port: ports of the server started when ``zmq_url`` is None (see
            :class:`MeshcatServer`).

    Raises:
        ViewerError: the server cannot start, or none answers at ``zmq_url``.
    """

    def __init__(self, platform: StewartPlatform | Design, *, zmq_url: str | None = None, open: bool = False,
                 zmq_port: int | None = None, http_port: int | None = None):
        meshcat = _import_meshcat()
        from pinocchio.visualize import MeshcatVisualizer

        self.platform = platform if isinstance(platform, StewartPlatform) else StewartPlatform(platform)
        self.server: MeshcatServer | None = None
        if zmq_url is None:
            self.server = MeshcatServer(zmq_port, http_port)
            zmq_url = self.server.zmq_url
        else:
            _probe(zmq_url)
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL; see .url
                self.meshcat = meshcat.Visualizer(zmq_url=zmq_url)
        except Exception as exc:
            if self.server is not None:
                self.server.close()
            raise ViewerError(f"cannot connect to the meshcat server at {zmq_url}: {exc}") from None
        import zmq

        # a server that stops answering raises (as ViewerError) instead of blocking for ever
        self.meshcat.window.zmq_socket.setsockopt(zmq.RCVTIMEO, 60_000)
        self.zmq_url = zmq_url
        self._closed = False
        self.visualizer = MeshcatVisualizer(self.platform.model, None, self.platform.visual_model)
        self.visualizer.initViewer(viewer=self.meshcat)
        self.visualizer.loadViewerModel(rootNodeName=_ROOT)
        self._geometry = list(self.platform.visual_model.geometryObjects)
        self._default_rgb = {g.name: tuple(float(c) for c in g.meshColor[:3]) for g in self._geometry}
        self._barrels = [f"leg{i}_barrel_0" for i in range(1, 7)]
        self.last_check: PoseCheck | None = None
        """The :class:`PoseCheck` of the last :meth:`show`."""
        self.colour_scale: ColourScale | None = None
        """The barrels' :class:`ColourScale` of the last good :meth:`show` or :meth:`animate` (None: default
        colours)."""
        self._set_scene()
        self.show(np.zeros(6))
        if open:
            webbrowser.open(self.url, new=2)

    # -- public ---------------------------------------------------------------------------------

    @property
    def url(self) -> str:
        """The viewer page (``http://127.0.0.1:<port>/static/``)."""
        return str(self.meshcat.url())

    def jupyter_cell(self, height: int = 400) -> Any:
        """The live page in a notebook cell (an IPython HTML iframe of :attr:`url`, ``height`` [px])."""
        return self.meshcat.jupyter_cell(height=height)

    @_server_call
    def show(self, pose: Any = None, *, colour_by: str | None = None, strict: bool = False) -> PoseCheck:
        """Show the platform at ``pose``.

        A bad pose (see :func:`check_pose`) leaves the scene at the last good pose, turns the legs
        at fault red and shows the reason in a red panel; it is returned, not raised (unless
        ``strict``).

        Args:
            pose: ``(6,)`` x, y, z [m], roll, pitch, yaw [rad] from neutral (world-frame position,
                ``R = Rx Ry Rz``); None: neutral.
            colour_by: colour the barrels by the static (holding) value of one of
                :data:`COLOUR_BY` at this pose, or None for the default colours.
            strict: raise :class:`~stewart_pin.errors.InputError` for a bad pose instead.

        Returns:
            The :class:`PoseCheck` (``.ok``, ``.message``).
        """
        quantity = _check_colour_by(colour_by)
        check = check_pose(self.platform, np.zeros(6) if pose is None else pose)
        self.last_check = check
        self._clear_animation()
        if not check.ok:
            if strict:
                raise InputError(check.message)
            rgb = {name: self._default_rgb[name] for name in self._barrels}
            for leg in check.bad_legs:
                rgb[self._barrels[leg - 1]] = _RED
            self._set_colours(rgb)
            self._panel("error", ["Unreachable pose; the view stays at the last good pose.", *check.problems],
                        alert=True, top=True)
            return check
        assert check.pose is not None
        self._display(self.platform.tree_state(check.pose).q)
        lines = [self.platform.design.name, f"pose: {_format_pose(check.pose)}"]
        scale = None
        rgb = {name: self._default_rgb[name] for name in self._barrels}
        if quantity is not None:
            evaluation = _static_evaluation(self.platform, check.pose)
            values = _quantity(evaluation, quantity)[0]
            scale = _colour_scale(quantity, self.platform.design, values)
            colours = scale.rgb(values)
            rgb = {name: tuple(colours[i]) for i, name in enumerate(self._barrels)}
        assert check.leg_lengths is not None
        lines.append("leg lengths [mm]: " + ", ".join(f"{v * 1e3:.1f}" for v in check.leg_lengths))
        if scale is not None:
            lines.append(f"barrels: {scale.label} holding the pose at rest [{scale.unit}]: "
                         + ", ".join(f"{v * scale.factor:.4g}" for v in values))
        self._set_colours(rgb)
        self.colour_scale = scale
        self._panel("info", lines, scale=scale)
        self._hide("error")
        self._hide("alert")
        return check

    @_server_call
    def animate(self, trajectory: Trajectory, evaluation: Any = None, colour_by: str | None = None, *,
                fps: float = DEFAULT_FPS, play: bool = True, repetitions: int = 1) -> AnimationSummary:
        """Animate ``trajectory`` at real time.

        The trajectory is resampled to ``fps`` frames per second (poses and colours linearly
        interpolated); a leg is red in every frame nearest to one of its flagged samples (so a
        short violation is not lost by the decimation) and a red banner shows while any limit is
        exceeded. The scene before playing shows the first frame.

        Args:
            trajectory: the motion (SPEC §2 conventions).
            evaluation: its :class:`~stewart_pin.evaluate.Evaluation` for this platform; computed
                when None.
            colour_by: one of :data:`COLOUR_BY`, or None for the default barrel colour.
            fps: frame rate [frames/s], 1 to 120.
            play: start playing at once (the viewer's "Animations" controls replay it).
            repetitions: how many times it plays.

        Returns:
            An :class:`AnimationSummary` (frames, colour range and unit, flagged frames, findings).

        Raises:
            InputError: bad ``colour_by``/``fps``, or an evaluation of another trajectory.
            UnreachablePoseError: a sample the kinematics cannot evaluate (a leg of zero length).
        """
        from meshcat.animation import Animation

        from stewart_pin.evaluate import evaluate

        quantity = _check_colour_by(colour_by)
        if not isinstance(trajectory, Trajectory):
            raise InputError(f"animate needs a Trajectory, got {type(trajectory).__name__}")
        fps = float(fps)
        if not 1.0 <= fps <= 120.0:
            raise InputError(f"fps must be within 1 to 120 frames/s, got {fps:g}")
        if evaluation is None:
            evaluation = evaluate(self.platform, trajectory)
        elif evaluation.time.shape != trajectory.time.shape or not np.allclose(evaluation.time, trajectory.time):
            raise InputError("the evaluation was computed on another trajectory (its time samples differ)")

        time = trajectory.time
        t0, duration = float(time[0]), trajectory.duration
        n_regular = int(math.floor(duration * fps + 1e-9)) + 1
        frame_times = t0 + np.arange(n_regular) / fps
        if frame_times[-1] < time[-1] - 1e-9:
            frame_times = np.append(frame_times, time[-1])
        n = frame_times.size
        poses = np.column_stack([np.interp(frame_times, time, trajectory.poses[:, j]) for j in range(6)])
        nearest = np.searchsorted(0.5 * (frame_times[:-1] + frame_times[1:]), time)
        leg_flags, platform_flags = _flags(evaluation)
        flagged = np.zeros((n, 6), dtype=bool)
        np.logical_or.at(flagged, nearest, leg_flags)
        platform_flagged = np.zeros(n, dtype=bool)
        np.logical_or.at(platform_flagged, nearest, platform_flags)
        any_flag = flagged.any(axis=1) | platform_flagged

        scale = None
        if quantity is None:
            rgb = np.broadcast_to(np.array([self._default_rgb[b] for b in self._barrels]), (n, 6, 3)).copy()
        else:
            values = _quantity(evaluation, quantity)
            scale = _colour_scale(quantity, self.platform.design, values)
            frame_values = np.column_stack([np.interp(frame_times, time, values[:, j]) for j in range(6)])
            rgb = scale.rgb(frame_values)
        rgb[flagged] = _RED

        qs = self.platform.tree_state(poses).q
        placements = self._placements(qs)  # {name: (positions (n, 3), quaternions (n, 4) x y z w)}
        anim = Animation(default_framerate=fps)
        keys = (frame_times - t0) * fps
        for k in range(n):
            with anim.at_frame(self.meshcat, float(keys[k])) as frame:
                for name, (pos, quat) in placements.items():
                    node = frame[f"{_ROOT}/visuals/{name}"]
                    node.set_property("position", "vector3", pos[k].tolist())
                    node.set_property("quaternion", "quaternion", quat[k].tolist())
                for i, name in enumerate(self._barrels):
                    frame[f"{_ROOT}/visuals/{name}/<object>"].set_property("material.color", "color",
                                                                           rgb[k, i].tolist())
                frame[f"{_HUD}/alert"].set_property("visible", "boolean", bool(any_flag[k]))

        # the still scene is the first frame
        self._display(qs[0])
        self._set_colours({name: tuple(rgb[0, i]) for i, name in enumerate(self._barrels)})
        findings = list(evaluation.findings)
        lines = [self.platform.design.name,
                 f"motion: {trajectory.name}, {duration:.2f} s at real time ({n} frames at {fps:g} fps)"]
        if findings:
            lines.append(f"{len(findings)} finding(s); a leg is red while it is beyond a limit:")
            lines += [f"leg {f.leg}: {f.limit} ({f.samples} samples from t = {f.first_time:.3f} s)" if f.leg
                      else f"platform: {f.limit} ({f.samples} samples from t = {f.first_time:.3f} s)"
                      for f in findings[:4]]
            if len(findings) > 4:
                lines.append(f"... and {len(findings) - 4} more (see the summary)")
        else:
            lines.append("feasible: no limit exceeded")
        if scale is not None:
            lines.append(f"barrels: {scale.label} [{scale.unit}]")
        self._panel("info", lines, scale=scale)
        self._hide("error")
        self._panel("alert", ["LIMIT EXCEEDED (red legs)"], alert=True, top=True)
        self._set_visible("alert", bool(any_flag[0]))
        self.meshcat.set_animation(anim, play=play, repetitions=int(repetitions))
        self._animated = True
        self.colour_scale = scale
        return AnimationSummary(trajectory.name, n, fps, duration, frame_times, scale, flagged, platform_flagged,
                                findings, evaluation)

    @_server_call
    def static_html(self) -> str:
        """The current scene (and animation) as one self-contained HTML page (no server, no network).

        meshcat's page replays the scene's commands asynchronously and the animation first; here
        they are replayed in order, the animation last, so that it binds to the objects it animates.
        """
        return _ordered_scene(str(self.meshcat.static_html()), f"{self.platform.design.name} - stewart-pin")

    def save_html(self, path: str | Path) -> Path:
        """Write :meth:`static_html` to ``path`` (UTF-8; parent folders are created) and return it."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(self.static_html(), encoding="utf-8")
        return path

    @_server_call
    def set_camera(self, target: Sequence[float] | None = None, offset: Sequence[float] | None = None) -> None:
        """Look at ``target`` from ``target + offset`` (world frame [m]); the user can still orbit and zoom.

        meshcat's orbit controls always look at the viewer's origin, so the platform and the
        ground grid are drawn shifted by ``-target``: ``target`` is at the viewer's origin and the
        orbit turns about it. The defaults frame the whole platform over its demanded pose range,
        seen from the front right and above, with room for the text panel at the bottom.
        """
        default_target, default_offset = self._framing()
        c = np.asarray(default_target if target is None else target, dtype=float)
        d = np.asarray(default_offset if offset is None else offset, dtype=float)
        if c.shape != (3,) or d.shape != (3,) or not (np.isfinite(c).all() and np.isfinite(d).all()):
            raise ShapeError(f"camera target and offset must be finite 3-vectors [m], got {c!r} and {d!r}")
        shift = np.eye(4)
        shift[:3, 3] = -c
        self.meshcat[f"/meshcat/{_ROOT}"].set_transform(shift)
        self.meshcat["/Grid"].set_transform(shift)
        self.meshcat["/Cameras/default"].set_transform(np.eye(4))
        # the camera lives in a y-up frame: world (x, y, z) -> (x, z, -y)
        self.meshcat["/Cameras/default/rotated/<object>"].set_property("position", [d[0], d[2], -d[1]])

    def close(self) -> None:
        """Disconnect, and stop the server this viewer started (if any). Idempotent."""
        if not getattr(self, "_closed", True):
            self._closed = True
            with contextlib.suppress(Exception):
                self.meshcat.window.zmq_socket.close(linger=0)
        if self.server is not None:
            self.server.close()

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Viewer({self.platform.design.name!r}, url={self.url!r})"

    # -- internals ------------------------------------------------------------------------------

    def _set_scene(self) -> None:
        vis = self.meshcat
        vis["/Background"].set_property("top_color", [0.97, 0.97, 0.98])
        vis["/Background"].set_property("bottom_color", [0.78, 0.80, 0.83])
        vis["/Axes"].set_property("visible", False)
        vis["/Grid"].set_property("visible", False)  # the base plate is the ground; the controls show it again
        self.set_camera()
        self._animated = False

    def _framing(self) -> tuple[np.ndarray, np.ndarray]:
        """Camera target and offset that fit the platform over its demanded range in the view (world frame [m])."""
        import pinocchio as pin

        model, data = self.platform.model, self.platform.model.createData()
        gdata = self.platform.visual_model.createData()
        # neutral and the extremes of the demanded range, one DOF at a time
        req = self.platform.design.requirements
        poses = [np.zeros(6)]
        for j in range(6):
            for value in (req.pose_min[j], req.pose_max[j]):
                pose = np.zeros(6)
                pose[j] = value
                if check_pose(self.platform, pose).ok:
                    poses.append(pose)
        placements = []
        for q in self.platform.tree_state(np.array(poses)).q:
            pin.forwardKinematics(model, data, q)
            pin.updateGeometryPlacements(model, data, self.platform.visual_model, gdata)
            placements += [(g, gdata.oMg[k].copy()) for k, g in enumerate(self._geometry)]
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        for g, m in placements:
            geo, rot = g.geometry, m.rotation
            extent = np.zeros(3)  # half-extents of the shape along the world axes [m]
            if hasattr(geo, "halfSide"):
                extent = np.abs(rot) @ np.asarray(geo.halfSide, dtype=float)
            elif hasattr(geo, "halfLength"):  # cylinder along its local z
                axis = np.abs(rot[:, 2])
                extent = float(geo.radius) * np.sqrt(np.clip(1.0 - axis**2, 0.0, 1.0)) + float(geo.halfLength) * axis
            elif hasattr(geo, "radius"):
                extent = np.full(3, float(geo.radius))
            lo = np.minimum(lo, m.translation - extent)
            hi = np.maximum(hi, m.translation + extent)
        centre = 0.5 * (lo + hi)
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        corners -= centre
        azimuth, elevation = math.radians(-35.0), math.radians(20.0)
        towards = np.array([math.cos(elevation) * math.cos(azimuth), math.cos(elevation) * math.sin(azimuth),
                            math.sin(elevation)])  # from the target to the camera
        right = np.cross(-towards, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right)
        up = np.cross(right, -towards)
        x, y, depth = corners @ right, corners @ up, corners @ towards
        tan_h, aspect = math.tan(math.radians(_FOV_DEG) / 2.0), 4.0 / 3.0
        # nearest distance at which the box spans 75 % of the view's height and 90 % of its width
        distance = float(np.max(depth)) + 0.1
        for _ in range(400):
            sy, sx = y / ((distance - depth) * tan_h), x / ((distance - depth) * tan_h * aspect)
            if np.ptp(sy) <= 1.5 and np.ptp(sx) <= 1.8:
                break
            distance *= 1.01
        # raise the platform on screen so that its middle sits 18 % of the half-height above the
        # centre (room for the bottom panel)
        middle = 0.5 * (sy.max() + sy.min())
        target = centre + up * (middle - 0.18) * distance * tan_h
        return target, distance * towards

    def _display(self, q: np.ndarray) -> None:
        self.visualizer.display(np.asarray(q, dtype=float))

    def _placements(self, qs: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        import pinocchio as pin

        model, data = self.platform.model, self.platform.model.createData()
        vmodel = self.platform.visual_model
        vdata = vmodel.createData()
        moving = [(k, g.name) for k, g in enumerate(self._geometry) if g.parentJoint != 0]
        pos = {name: np.empty((len(qs), 3)) for _, name in moving}
        quat = {name: np.empty((len(qs), 4)) for _, name in moving}
        for f, q in enumerate(qs):
            pin.forwardKinematics(model, data, q)
            pin.updateGeometryPlacements(model, data, vmodel, vdata)
            for k, name in moving:
                m = vdata.oMg[k]
                pos[name][f] = m.translation
                quat[name][f] = pin.Quaternion(m.rotation).coeffs()  # x, y, z, w (three.js order)
        return {name: (pos[name], quat[name]) for _, name in moving}

    def _clear_animation(self) -> None:
        if getattr(self, "_animated", False):
            from meshcat.animation import Animation

            self.meshcat.set_animation(Animation(), play=False)
            self._animated = False
        self._hide("alert")

    def _set_colours(self, rgb: dict[str, tuple[float, ...]]) -> None:
        for name, c in rgb.items():
            self.meshcat[f"{_ROOT}/visuals/{name}"].set_property("color", [float(c[0]), float(c[1]), float(c[2]), 1.0])

    def _panel(self, name: str, lines: Sequence[str], *, scale: ColourScale | None = None, alert: bool = False,
               top: bool = False) -> None:
        """A text panel attached to the camera: at the top (centred) or at the bottom."""
        import meshcat.geometry as mg

        png, aspect = _panel_png(lines, scale=scale, alert=alert)
        view_h = _hud_height()
        width = 1.2 * view_h  # fits a view at least 1.2 times as wide as it is tall (800 x 600: 1.33)
        height = width * aspect
        limit = (0.36 if top else 0.30) * view_h
        if height > limit:
            width, height = width * limit / height, limit
        margin = 0.04 * view_h
        y = view_h / 2 - margin - height / 2 if top else -view_h / 2 + margin + height / 2
        texture = mg.ImageTexture(mg.PngImage(png))
        material = mg.MeshBasicMaterial(map=texture, transparent=True, depthTest=False, depthWrite=False)
        node = self.meshcat[f"{_HUD}/{name}"]
        node.set_object(_HudPanel(_PlaneGeometry(width, height), material))
        transform = np.eye(4)
        transform[:3, 3] = [0.0, y, -_HUD_DEPTH]
        node.set_transform(transform)
        self._set_visible(name, True)

    def _set_visible(self, name: str, visible: bool) -> None:
        self.meshcat[f"{_HUD}/{name}"].set_property("visible", bool(visible))

    def _hide(self, name: str) -> None:
        self._set_visible(name, False)


_COMMAND = re.compile(
    r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]*)"\)\s*'
    r"\.then\(res => res\.arrayBuffer\(\)\)\s*"
    r"\.then\(buffer => viewer\.handle_command_bytearray\(new Uint8Array\(buffer\)\)\);"
)


def _ordered_scene(html: str, title: str) -> str:
    """meshcat's static page with its commands replayed synchronously, in order, animations last."""
    import base64

    import umsgpack

    blobs = _COMMAND.findall(html)
    if not blobs:
        return html
    scene, animations = [], []
    for blob in blobs:
        try:
            kind = umsgpack.unpackb(base64.b64decode(blob)).get("type")
        except Exception:  # not ours to judge: keep it in place
            kind = None
        (animations if kind == "set_animation" else scene).append(blob)
    ordered = ",\n".join(f'"{b}"' for b in scene + animations)
    script = ("(function () {\n  var commands = [\n" + ordered + "\n  ];\n"
              "  for (var i = 0; i < commands.length; i++) {\n"
              "    var raw = atob(commands[i]);\n"
              "    var bytes = new Uint8Array(raw.length);\n"
              "    for (var j = 0; j < raw.length; j++) { bytes[j] = raw.charCodeAt(j); }\n"
              "    viewer.handle_command_bytearray(bytes);\n"
              "  }\n})();\n")
    first = _COMMAND.search(html)
    assert first is not None
    head, tail = html[:first.start()], _COMMAND.sub("", html[first.start():])
    page = head + script + tail
    escaped = title.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    return page.replace("<title>MeshCat</title>", f"<title>{escaped}</title>", 1)


class _PlaneGeometry:
    """A three.js ``PlaneGeometry`` (in the x-y plane, facing +z) for meshcat."""

    field = "geometries"

    def __init__(self, width: float, height: float):
        import uuid

        self.uuid = str(uuid.uuid1())
        self.width, self.height = float(width), float(height)

    def intrinsic_transform(self) -> np.ndarray:
        return np.eye(4)

    def lower_in_object(self, object_data: dict) -> str:
        object_data.setdefault(self.field, []).append(
            {"uuid": self.uuid, "type": "PlaneGeometry", "width": self.width, "height": self.height,
             "widthSegments": 1, "heightSegments": 1})
        return self.uuid


def _hud_panel_class():
    import meshcat.geometry as mg

    class HudPanel(mg.Mesh):
        """A mesh drawn after the scene (on top of it)."""

        def lower(self) -> dict:
            data = super().lower()
            data["object"]["renderOrder"] = 1000
            return data

    return HudPanel


def _HudPanel(geometry: _PlaneGeometry, material: Any) -> Any:  # noqa: N802 - reads as a class
    return _hud_panel_class()(geometry, material)


def _static_evaluation(platform: StewartPlatform, pose: np.ndarray):
    """Forces, pressures and commands holding ``pose`` at rest (a two-sample stationary motion)."""
    from stewart_pin.evaluate import evaluate

    poses = np.tile(np.asarray(pose, dtype=float), (2, 1))
    still = Trajectory(np.array([0.0, 1.0]), poses, np.zeros((2, 6)), np.zeros((2, 6)), name="held at rest")
    return evaluate(platform, still)


def show(platform: StewartPlatform | Design, pose: Any = None, *, colour_by: str | None = None,
         zmq_url: str | None = None, open: bool = False) -> Viewer:
    """Start a :class:`Viewer` (with its own server unless ``zmq_url``) and show ``pose``.

    Args:
        platform: the platform (or a design).
        pose: ``(6,)`` x, y, z [m], roll, pitch, yaw [rad] from neutral; None: neutral.
        colour_by: one of :data:`COLOUR_BY` (static holding values), or None.
        zmq_url: a running meshcat server to use instead of starting one.
        open: open the page in the default web browser.

    Returns:
        The :class:`Viewer` (``.url``; ``.close()`` when done). A bad pose is printed on stderr and
        shown in the view; the viewer is returned either way.
    """
    viewer = Viewer(platform, zmq_url=zmq_url, open=open)
    check = viewer.show(pose, colour_by=colour_by)
    if not check.ok:
        print(check.message, file=sys.stderr)
    return viewer


# ------------------------------------------------------------------------------------------------
# the command line
# ------------------------------------------------------------------------------------------------


def motion_trajectory(design: Design, name: str, *, sample_rate: float = 1000.0) -> Trajectory:
    """The named motion of :data:`MOTIONS`: a basic motion, or ``combined`` (all six DOF together).

    Raises:
        InputError: an unknown name (the message lists the known ones).
    """
    from stewart_pin.trajectory import named_motion

    return named_motion(design, name, sample_rate=sample_rate)


def _pose_from_edge(pose: Sequence[float]) -> np.ndarray:
    """mm, mm, mm, deg, deg, deg -> m, m, m, rad, rad, rad (non-finite values pass through)."""
    try:
        p = np.asarray(pose, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"pose must be 6 numbers ({_UNITS_EDGE}), got {pose!r}") from None
    if p.shape != (6,):
        raise ShapeError(f"pose must be 6 numbers ({_UNITS_EDGE}), got {p.size}")
    return np.concatenate([p[:3] * 1e-3, np.radians(p[3:])])


def run_view(design: Design, *, pose: Sequence[float] | None = None, motion: str | None = None,
             html: str | Path | None = None, colour_by: str | None = None, open_browser: bool = False,
             hold: bool = True, zmq_port: int | None = None, http_port: int | None = None,
             out: TextIO | None = None, err: TextIO | None = None) -> int:
    """Show a design in the browser: the ``stewart-pin view`` command.

    Starts meshcat's server on 127.0.0.1, prints the page's URL, shows the design at ``pose``
    (neutral when None) or animates ``motion`` at real time, optionally coloured; with ``html``
    writes a self-contained HTML file of the scene instead of serving it. A bad pose, an unknown
    motion, an unwritable file or a server that cannot start is printed as an error message,
    never as a traceback.

    Args:
        design: the design.
        pose: ``(6,)`` x, y, z [mm], roll, pitch, yaw [deg] from neutral (world-frame position,
            ``R = Rx Ry Rz``).
        motion: one of :data:`MOTIONS` (exclusive with ``pose``).
        html: write the static HTML to this file and return (no server kept).
        colour_by: one of :data:`COLOUR_BY`.
        open_browser: open the page (or the written file) in the default browser.
        hold: keep serving until Ctrl-C (ignored with ``html``).
        zmq_port, http_port: server ports (see :class:`MeshcatServer`).
        out, err: streams for messages and errors (stdout, stderr).

    Returns:
        Exit status: 0 shown; 1 the pose is unreachable (the message says why; the view shows
        the neutral pose and the reason); 2 bad input, an unwritable file or no server.
    """
    out = sys.stdout if out is None else out
    err = sys.stderr if err is None else err
    viewer: Viewer | None = None
    try:
        if pose is not None and motion is not None:
            raise InputError("give either a pose or a motion, not both")
        _check_colour_by(colour_by)
        trajectory = None if motion is None else motion_trajectory(design, motion)
        target = None if pose is None else _pose_from_edge(pose)
        viewer = Viewer(design, zmq_port=zmq_port, http_port=http_port)
        status = 0
        if trajectory is not None:
            summary = viewer.animate(trajectory, colour_by=colour_by)
            print(summary.summary(), file=out)
        else:
            check = viewer.show(target, colour_by=colour_by)
            if not check.ok:
                print(f"stewart-pin view: error: {check.message}", file=err)
                status = 1
            else:
                assert check.pose is not None
                print(f"{design.name}: {_format_pose(check.pose)}", file=out)
                if viewer.colour_scale is not None:
                    print("  " + viewer.colour_scale.describe(), file=out)
        if html is not None:
            try:
                path = viewer.save_html(html)
            except OSError as exc:
                print(f"stewart-pin view: error: cannot write {html}: {exc.strerror or exc}", file=err)
                return 2
            print(f"wrote {path} (self-contained: opens without a server)", file=out)
            if open_browser:
                webbrowser.open(path.resolve().as_uri(), new=2)
            return status
        print(f"meshcat viewer at {viewer.url}" + (" (Ctrl-C to stop)" if hold else ""), file=out)
        out.flush()
        if open_browser:
            webbrowser.open(viewer.url, new=2)
        if hold:
            with contextlib.suppress(KeyboardInterrupt):
                threading.Event().wait()
        return status
    except StewartError as exc:
        print(f"stewart-pin view: error: {exc}", file=err)
        return 2
    finally:
        if viewer is not None:
            viewer.close()


def add_view_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``view`` options to an argparse (sub)parser and make :func:`command_view` its handler."""
    parser.add_argument("--design", type=Path, default=None,
                        help="design file (TOML, SI units); the paper's platform when omitted")
    what = parser.add_mutually_exclusive_group()
    what.add_argument("--pose", type=float, nargs=6, metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"), default=None,
                      help="show this pose: displacement from neutral, x y z in mm and roll pitch yaw in deg "
                           "(R = Rx Ry Rz); neutral when neither --pose nor --motion is given")
    what.add_argument("--motion", choices=MOTIONS, default=None,
                      help="animate this motion at real time (the paper's basic motions, or all six DOF combined)")
    parser.add_argument("--html", type=Path, default=None, metavar="FILE",
                        help="write the scene as one self-contained HTML file (opens without a server) and exit")
    parser.add_argument("--colour-by", choices=COLOUR_BY, default=None,
                        help="colour each leg by its actuator force [N], cap-end chamber pressure [bar] or valve "
                             "command [V]; legs beyond a limit turn red")
    parser.add_argument("--open", action="store_true", help="open the page in the default web browser")
    parser.set_defaults(func=command_view)
    return parser


def command_view(args: argparse.Namespace) -> int:
    """Run :func:`run_view` from parsed :func:`add_view_arguments` options (exit status)."""
    from stewart_pin.design import load_design, paper_design

    try:
        design = paper_design() if args.design is None else load_design(args.design)
    except StewartError as exc:
        print(f"stewart-pin view: error: {exc}", file=sys.stderr)
        return 2
    return run_view(design, pose=args.pose, motion=args.motion, html=args.html, colour_by=args.colour_by,
                    open_browser=args.open)
