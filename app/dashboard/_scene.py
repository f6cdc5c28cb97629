"""The 3D scene of one tab: the planar arm, the task circle, traces and ghosts.

The arm lies in the z = 0 plane (viser's up axis is +z). It is a kinematic tree of
frames ``/arm/j1/j2/j3`` rotated by the relative joint angles, so a pose update is
one quaternion per joint. ``/arm_tip`` is a world-space marker at the tip (what the
browser tests read). A second arm ``/compare`` shows another solution beside the
selected one (drawn over it, thinner and translucent).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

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


def _rot_z(angle: float) -> tuple[float, float, float, float]:
    return (math.cos(angle / 2.0), 0.0, 0.0, math.sin(angle / 2.0))


def _circle_points(cx: float, cy: float, r: float, n: int = 160, *, dashed: bool = False, z: float = 0.0) -> FloatArray:
    a = np.linspace(0.0, 2.0 * math.pi, n + 1)
    p = np.stack([cx + r * np.cos(a), cy + r * np.sin(a), np.full_like(a, z)], axis=1)
    seg = np.stack([p[:-1], p[1:]], axis=1)
    return seg[::2] if dashed else seg


def _lighten(color: RGB, amount: float) -> RGB:
    return tuple(round(c + (255 - c) * amount) for c in color)  # type: ignore[return-value]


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
        scene.configure_environment_map(None)
        scene.configure_default_lights(cast_shadow=False)
        scene.add_grid(
            "/grid",
            width=18.0,
            height=18.0,
            plane="xy",
            cell_size=0.5,
            section_size=1.0,
            position=(2.0, 0.0, -0.06),
            shadow_opacity=0.0,
            cell_color=(232, 232, 232),
            section_color=(212, 212, 212),
        )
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
        self._trace: viser.LineSegmentsHandle | None = None
        self._ghosts: viser.LineSegmentsHandle | None = None
        self._circle: viser.LineSegmentsHandle | None = None
        self._workspace: list[viser.LineSegmentsHandle] = []
        self._start: viser.IcosphereHandle | None = None
        self._label: viser.LabelHandle | None = None
        self._task_key: tuple[float, ...] | None = None
        self._reach_key: tuple[float, ...] | None = None

    def set_task(self, radius: float, center: float, *, valid: bool) -> None:
        """The task circle (red when it makes the inputs invalid) and its start point."""
        key = (radius, center, float(valid))
        if key == self._task_key:
            return
        self._task_key = key
        color = CIRCLE_COLOR if valid else INVALID_COLOR
        self._circle = self._scene.add_line_segments(
            "/task/circle", _circle_points(center, 0.0, radius, z=0.01), colors=color, thickness=0.05
        )
        self._start = self._scene.add_icosphere(
            "/task/start",
            radius=0.1,
            color=START_COLOR if valid else INVALID_COLOR,
            subdivisions=2,
            position=(center - radius, 0.0, 0.02),
            cast_shadow=False,
            receive_shadow=False,
        )

    def set_workspace(self, inner: float, outer: float) -> None:
        """Dashed circles at the arm's reach (and its inner hole, if any)."""
        key = (inner, outer)
        if key == self._reach_key:
            return
        self._reach_key = key
        for h in self._workspace:
            h.remove()
        self._workspace = [
            self._scene.add_line_segments(
                "/workspace/outer", _circle_points(0, 0, outer, 240, dashed=True), colors=WORKSPACE_COLOR, thickness=0.03
            )
        ]
        if inner > 1e-9:
            self._workspace.append(
                self._scene.add_line_segments(
                    "/workspace/inner", _circle_points(0, 0, inner, 120, dashed=True), colors=WORKSPACE_COLOR, thickness=0.03
                )
            )

    def set_arm(self, lengths: Sequence[float], color: RGB, *, dim: bool = False) -> None:
        """(Re)build the arm for ``lengths``; ``dim`` greys it (kept from the last valid input)."""
        color = _lighten((150, 150, 150), 0.2) if dim else color
        if self._arm is None or self._arm.lengths != tuple(float(v) for v in lengths):
            self._arm = _ArmNodes(self._scene, "/arm", lengths, color)
        elif color != self._arm_color:
            self._arm.color(color)
        self._arm_color = color

    def pose(self, theta: Sequence[float]) -> None:
        """Put the arm (and the tip marker) at θ."""
        if self._arm is None:
            return
        self._arm.pose(theta)
        tip = forward(self._arm.lengths, np.asarray(theta, dtype=float)[None, :])[0, -1]
        self.tip.position = (float(tip[0]), float(tip[1]), 0.08)

    def set_compare(self, lengths: Sequence[float] | None, color: RGB = (0, 0, 0)) -> None:
        """Show (or with ``None`` hide) the second arm."""
        if lengths is None:
            if self._compare is not None:
                self._compare.visible(False)
            return
        if self._compare is None or self._compare.lengths != tuple(float(v) for v in lengths):
            self._compare = _ArmNodes(self._scene, "/compare", lengths, color, scale=0.7, opacity=0.55)
        else:
            self._compare.color(color)
            self._compare.visible(True)

    def pose_compare(self, theta: Sequence[float]) -> None:
        """Put the second arm at θ."""
        if self._compare is not None:
            self._compare.pose(theta)

    def set_trace(self, joints: FloatArray | None, color: RGB) -> None:
        """Paths of the joints and the tip over one period (joints: (T, n+1, 2)), or hide."""
        if joints is None:
            if self._trace is not None:
                self._trace.visible = False
            return
        segs = []
        colors = []
        n = joints.shape[1] - 1
        for j in range(1, n + 1):
            p = np.concatenate([joints[:, j, :], np.full((joints.shape[0], 1), 0.03)], axis=1)
            segs.append(np.stack([p[:-1], p[1:]], axis=1))
            shade = _lighten(color, 0.55 * (n - j) / max(n - 1, 1))
            colors.append(np.tile(np.array(shade, dtype=np.uint8), (p.shape[0] - 1, 2, 1)))
        self._trace = self._scene.add_line_segments(
            "/trace", np.concatenate(segs), colors=np.concatenate(colors), thickness=0.035
        )

    def set_ghosts(self, joints: FloatArray | None, color: RGB) -> None:
        """Stroboscopic poses (joints: (K, n+1, 2), in time order), or hide."""
        if joints is None:
            if self._ghosts is not None:
                self._ghosts.visible = False
            return
        segs = []
        colors = []
        K = joints.shape[0]
        for k in range(K):
            p = np.concatenate([joints[k], np.full((joints.shape[1], 1), -0.01)], axis=1)
            segs.append(np.stack([p[:-1], p[1:]], axis=1))
            shade = _lighten(color, 0.75 * (1.0 - k / max(K - 1, 1)))
            colors.append(np.tile(np.array(shade, dtype=np.uint8), (p.shape[0] - 1, 2, 1)))
        self._ghosts = self._scene.add_line_segments(
            "/ghosts", np.concatenate(segs), colors=np.concatenate(colors), thickness=0.04
        )

    def set_message(self, text: str | None) -> None:
        """A label in the scene (e.g. 'invalid input: last valid arm shown')."""
        if text is None:
            if self._label is not None:
                self._label.visible = False
            return
        self._label = self._scene.add_label("/message", text, position=(0.0, -1.2, 0.2), anchor="top-left")
