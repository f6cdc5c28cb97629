"""The 3D scene of one tab: the planar arm, the task circle, traces and ghosts.

The arm lies in the z = 0 plane (viser's up axis is +z). It is a kinematic tree of
frames ``/arm/j1/j2/j3`` rotated by the relative joint angles, so a pose update is
one quaternion per joint. ``/arm_tip`` is a world-space marker at the tip (what the
browser tests read). A second arm ``/compare`` shows another solution beside the
selected one (drawn over it, thinner and translucent).

Curves (the task circle, the workspace boundary, traces, ghosts, the floor grid) are
thin flat ribbons of triangles, not viser's line segments or grid: in a software-
rendered browser (headless Chromium, SwiftShader) fat lines and the grid shader
made every frame ~90 ms, ribbons keep playback above 20 frames per second. Nodes are
made once and then updated in place.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import viser
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
RGB = tuple[int, int, int]

LINK_WIDTH = 0.16
"""Width of a link bar [length units]."""
LINK_HEIGHT = 0.08
"""Thickness of a link bar."""
JOINT_RADIUS = 0.13
"""Radius of a joint sphere."""
GHOSTS = 12
"""Number of stroboscopic arm poses (the paper's Fig. 7)."""
CIRCLE_COLOR: RGB = (30, 30, 30)
INVALID_COLOR: RGB = (200, 40, 40)
START_COLOR: RGB = (20, 150, 60)
JOINT_COLOR: RGB = (60, 60, 60)
WORKSPACE_COLOR: RGB = (185, 185, 185)
GRID_COLOR: RGB = (226, 226, 226)
CRITICAL_COLOR: RGB = (222, 120, 30)
"""The critical radii |l₁ ± l₂ ± l₃| (the fiber-topology picture), thin dashed circles about the base."""
RIBBON = 0.045
"""Width of the circle and trace ribbons [length units]."""


def _rot_z(angle: float) -> tuple[float, float, float, float]:
    return (math.cos(angle / 2.0), 0.0, 0.0, math.sin(angle / 2.0))


def _lighten(color: RGB, amount: float) -> RGB:
    return tuple(round(c + (255 - c) * amount) for c in color)  # type: ignore[return-value]


def ribbons(paths: Sequence[FloatArray], width: float, *, z: float = 0.0) -> tuple[NDArray[np.float32], NDArray[np.uint32]]:
    """One triangle mesh of flat ribbons of ``width`` along planar polylines (each (N, 2)), at height z."""
    verts: list[FloatArray] = []
    faces: list[NDArray[np.int64]] = []
    base = 0
    for path in paths:
        p = np.asarray(path, dtype=float)
        if len(p) < 2:
            continue
        d = np.gradient(p, axis=0)
        d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
        normal = np.stack([-d[:, 1], d[:, 0]], axis=1) * (width / 2.0)
        left, right = p + normal, p - normal
        v = np.empty((2 * len(p), 3))
        v[0::2, :2], v[1::2, :2], v[:, 2] = left, right, z
        i = base + 2 * np.arange(len(p) - 1)
        faces.append(np.concatenate([np.stack([i, i + 1, i + 2], 1), np.stack([i + 1, i + 3, i + 2], 1)]))
        verts.append(v)
        base += len(v)
    if not verts:
        return np.zeros((3, 3), np.float32), np.array([[0, 1, 2]], np.uint32)
    return np.concatenate(verts).astype(np.float32), np.concatenate(faces).astype(np.uint32)


def circle_path(cx: float, cy: float, r: float, n: int = 160) -> FloatArray:
    """A closed polyline around a circle, shape (n+1, 2)."""
    a = np.linspace(0.0, 2.0 * math.pi, n + 1)
    return np.stack([cx + r * np.cos(a), cy + r * np.sin(a)], axis=1)


def dashes(path: FloatArray, every: int = 2) -> list[FloatArray]:
    """Every other piece of a polyline (a dashed line)."""
    return [path[i : i + every] for i in range(0, len(path) - 1, 2 * (every - 1) or 2)]


class _ArmNodes:
    """One drawn arm: frames, link bars and joint spheres."""

    def __init__(
        self,
        scene: viser.SceneApi,
        root: str,
        lengths: Sequence[float],
        color: RGB,
        *,
        scale: float = 1.0,
        opacity: float | None = None,
    ) -> None:
        self.root = root
        self.lengths = tuple(float(v) for v in lengths)
        self.frames: list[viser.FrameHandle] = []
        self.links: list[viser.BoxHandle] = []
        parent = root
        for i, length in enumerate(self.lengths):
            name = f"{parent}/j{i + 1}"
            pos = (0.0, 0.0, 0.0) if i == 0 else (self.lengths[i - 1], 0.0, 0.0)
            self.frames.append(scene.add_frame(name, show_axes=False, position=pos))
            self.links.append(
                scene.add_box(
                    f"{name}/link",
                    color=color,
                    dimensions=(length, LINK_WIDTH * scale, LINK_HEIGHT * scale),
                    position=(length / 2.0, 0.0, 0.0),
                    opacity=opacity,
                    cast_shadow=False,
                    receive_shadow=False,
                )
            )
            scene.add_icosphere(
                f"{name}/joint",
                radius=JOINT_RADIUS * scale,
                color=JOINT_COLOR,
                subdivisions=2,
                opacity=opacity,
                cast_shadow=False,
                receive_shadow=False,
            )
            parent = name
        scene.add_icosphere(
            f"{parent}/tip",
            radius=JOINT_RADIUS * 0.8 * scale,
            color=JOINT_COLOR,
            subdivisions=2,
            position=(self.lengths[-1], 0.0, 0.0),
            opacity=opacity,
            cast_shadow=False,
            receive_shadow=False,
        )

    def pose(self, theta: Sequence[float]) -> None:
        for frame, angle in zip(self.frames, theta, strict=True):
            frame.wxyz = _rot_z(float(angle))

    def color(self, color: RGB) -> None:
        for link in self.links:
            link.color = color

    def visible(self, visible: bool) -> None:
        for frame in self.frames[:1]:
            frame.visible = visible


def forward(lengths: Sequence[float], theta: FloatArray) -> FloatArray:
    """Base, joints and tip of poses θ (T, n) in the plane, shape (T, n+1, 2) (display only)."""
    th = np.atleast_2d(theta)
    phi = np.cumsum(th, axis=1)
    steps = np.stack([np.asarray(lengths)[None, :] * np.cos(phi), np.asarray(lengths)[None, :] * np.sin(phi)], axis=2)
    pts = np.concatenate([np.zeros((th.shape[0], 1, 2)), np.cumsum(steps, axis=1)], axis=1)
    return pts


class ArmScene:
    """The scene of one tab (``client.scene``)."""

    def __init__(self, scene: viser.SceneApi) -> None:
        self._scene = scene
        self._meshes: dict[str, viser.MeshHandle] = {}
        scene.configure_environment_map(None)
        scene.configure_default_lights(cast_shadow=False)
        grid = [np.array([[x, -8.0], [x, 8.0]]) for x in range(-5, 13)] + [np.array([[-5.0, y], [12.0, y]]) for y in range(-8, 9)]
        self._mesh("/grid", grid, GRID_COLOR, width=0.02, z=-0.08)
        scene.add_cylinder(
            "/base",
            radius=0.32,
            height=0.12,
            color=(90, 90, 90),
            position=(0.0, 0.0, -0.06),
            cast_shadow=False,
            receive_shadow=False,
        )
        self._arm: _ArmNodes | None = None
        self._compare: _ArmNodes | None = None
        self._arm_color: RGB = (31, 119, 180)
        self.tip = scene.add_icosphere(
            "/arm_tip",
            radius=0.07,
            color=(241, 196, 15),
            subdivisions=2,
            position=(0.0, 0.0, 0.08),
            cast_shadow=False,
            receive_shadow=False,
        )
        self._start: viser.IcosphereHandle | None = None
        self._label: viser.LabelHandle | None = None
        self._task_key: tuple[float, ...] | None = None
        self._reach_key: tuple[float, ...] | None = None
        self._critical_key: tuple[float, ...] | None = None
        self._critical_labels: list[viser.LabelHandle] = []
        self.on_pose: Callable[[FloatArray], None] | None = None
        """Called with the joints (n+1, 2) of every pose shown (the obstacles part colours links inside discs)."""
        self.on_ghosts: Callable[[FloatArray | None], None] | None = None
        """Called with the ghosts' joints (K, n+1, 2), or ``None`` when they are hidden."""

    def _mesh(
        self, name: str, paths: Sequence[FloatArray], color: RGB, *, width: float = RIBBON, z: float = 0.0
    ) -> viser.MeshHandle:
        """Create or update the ribbon mesh ``name`` (updated in place: no new scene node)."""
        vertices, faces = ribbons(paths, width, z=z)
        handle = self._meshes.get(name)
        if handle is None or handle.faces.shape != faces.shape:
            if handle is not None:
                handle.remove()
            handle = self._scene.add_mesh_simple(
                name, vertices, faces, color=color, side="double", flat_shading=True, cast_shadow=False, receive_shadow=False
            )
            self._meshes[name] = handle
            return handle
        handle.vertices = vertices
        handle.color = color
        handle.visible = True
        return handle

    def _hide(self, name: str) -> None:
        handle = self._meshes.get(name)
        if handle is not None:
            handle.visible = False

    def set_task(self, radius: float, center: float, *, valid: bool) -> None:
        """The task circle (red when it makes the inputs invalid) and its start point."""
        key = (radius, center, float(valid))
        if key == self._task_key:
            return
        self._task_key = key
        self._mesh("/task/circle", [circle_path(center, 0.0, radius)], CIRCLE_COLOR if valid else INVALID_COLOR, z=0.01)
        if self._start is None:
            self._start = self._scene.add_icosphere(
                "/task/start", radius=0.1, color=START_COLOR, subdivisions=2, cast_shadow=False, receive_shadow=False
            )
        self._start.position = (center - radius, 0.0, 0.02)
        self._start.color = START_COLOR if valid else INVALID_COLOR

    def set_path(self, path: FloatArray, *, valid: bool) -> None:
        """Any closed task path x(t) (points (N, 2), the first the start x(t₀)), red when the inputs are invalid."""
        pts = np.asarray(path, dtype=float)
        key = (hash(pts.tobytes()), float(valid))
        if key == self._task_key:
            return
        self._task_key = key
        self._mesh("/task/circle", [pts], CIRCLE_COLOR if valid else INVALID_COLOR, z=0.01)
        if self._start is None:
            self._start = self._scene.add_icosphere(
                "/task/start", radius=0.1, color=START_COLOR, subdivisions=2, cast_shadow=False, receive_shadow=False
            )
        self._start.position = (float(pts[0, 0]), float(pts[0, 1]), 0.02)
        self._start.color = START_COLOR if valid else INVALID_COLOR

    def set_critical(self, radii: Sequence[float]) -> None:
        """Thin dashed circles about the base at the critical radii |l₁ ± l₂ ± l₃| (3 links), each labelled.

        Where the task crosses one, the self-motion fiber changes shape and homotopy classes are not defined.
        """
        key = tuple(float(d) for d in radii)
        if key == self._critical_key:
            return
        self._critical_key = key
        for label in self._critical_labels:
            label.remove()
        self._critical_labels = []
        if not key:
            self._hide("/critical")
            return
        paths = [p for d in key for p in dashes(circle_path(0.0, 0.0, d, max(48, int(40 * d))), 2)]
        self._mesh("/critical", paths, CRITICAL_COLOR, width=0.025, z=-0.015)
        for i, d in enumerate(key):
            a = math.radians(-100.0 + 12.0 * i)  # below the base, spread so the labels do not overlap
            self._critical_labels.append(
                self._scene.add_label(
                    f"/critical_label{i}",
                    f"critical radius {d:.3g}" if i else f"critical radius |l₁ ± l₂ ± l₃| = {d:.3g}",
                    position=(d * math.cos(a), d * math.sin(a), 0.05),
                    font_screen_scale=0.7,
                    anchor="center-left",
                )
            )

    def set_workspace(self, inner: float, outer: float) -> None:
        """Dashed circles at the arm's reach (and its inner hole, if any)."""
        key = (inner, outer)
        if key == self._reach_key:
            return
        self._reach_key = key
        paths = dashes(circle_path(0.0, 0.0, outer, 240), 2)
        if inner > 1e-9:
            paths += dashes(circle_path(0.0, 0.0, inner, 120), 2)
        self._mesh("/workspace", paths, WORKSPACE_COLOR, width=0.03, z=-0.02)

    def set_arm(self, lengths: Sequence[float], color: RGB, *, dim: bool = False) -> None:
        """(Re)build the arm for ``lengths``; ``dim`` greys it (kept from the last valid input)."""
        color = _lighten((150, 150, 150), 0.2) if dim else color
        if self._arm is None or self._arm.lengths != tuple(float(v) for v in lengths):
            if self._arm is not None and len(self._arm.lengths) != len(lengths):
                self._arm.frames[0].remove()  # 3 ↔ 4 links: no link of the old arm may stay behind
            self._arm = _ArmNodes(self._scene, "/arm", lengths, color)
        elif color != self._arm_color:
            self._arm.color(color)
        self._arm_color = color

    def pose(self, theta: Sequence[float]) -> None:
        """Put the arm (and the tip marker) at θ."""
        if self._arm is None:
            return
        self._arm.pose(theta)
        joints = forward(self._arm.lengths, np.asarray(theta, dtype=float)[None, :])[0]
        tip = joints[-1]
        self.tip.position = (float(tip[0]), float(tip[1]), 0.08)
        if self.on_pose is not None:
            self.on_pose(joints)

    def set_compare(self, lengths: Sequence[float] | None, color: RGB = (0, 0, 0)) -> None:
        """Show (or with ``None`` hide) the second arm."""
        if lengths is None:
            if self._compare is not None:
                self._compare.visible(False)
            return
        if self._compare is None or self._compare.lengths != tuple(float(v) for v in lengths):
            if self._compare is not None and len(self._compare.lengths) != len(lengths):
                self._compare.frames[0].remove()
            self._compare = _ArmNodes(self._scene, "/compare", lengths, color, scale=0.7, opacity=0.55)
        else:
            self._compare.color(color)
            self._compare.visible(True)

    def pose_compare(self, theta: Sequence[float]) -> None:
        """Put the second arm at θ."""
        if self._compare is not None:
            self._compare.pose(theta)

    def set_trace(self, joints: FloatArray | None, color: RGB) -> None:
        """Paths of the elbow joints over one period (joints: (T, n+1, 2)), or hide.

        The tip's path is the task circle itself (drawn already), so it is left out.
        """
        n = 0 if joints is None else joints.shape[1] - 1
        for j in range(1, 4):
            name = f"/trace/joint{j}"
            if joints is None or j >= n:
                self._hide(name)
                continue
            shade = _lighten(color, 0.45 * (n - 1 - j) / max(n - 2, 1))
            self._mesh(name, [joints[:, j, :]], shade, width=0.035, z=0.03)

    def set_ghosts(self, joints: FloatArray | None, color: RGB) -> None:
        """Stroboscopic poses (joints: (K, n+1, 2), in time order), or hide; later thirds are darker."""
        if self.on_ghosts is not None:
            self.on_ghosts(joints)
        groups = [] if joints is None else np.array_split(np.arange(joints.shape[0]), 3)
        for g in range(3):
            name = f"/ghosts/part{g}"
            if joints is None:
                self._hide(name)
                continue
            part = [joints[k] for k in groups[g]]
            self._mesh(name, part, _lighten(color, 0.6 - 0.25 * g), width=0.05, z=-0.01)

    def set_message(self, text: str | None) -> None:
        """A label in the scene (e.g. 'invalid input: last valid arm shown')."""
        if text is None:
            if self._label is not None:
                self._label.visible = False
            return
        self._label = self._scene.add_label("/message", text, position=(0.0, -1.2, 0.2), anchor="top-left")
