"""Obstacle discs in a tab: the Task folder's potential controls, the discs in the 3D scene, the red links.

:func:`build_obstacle_controls` adds to the Task folder the potential (none,
manipulability, obstacles), ρ and a sub-folder listing the discs, with the boxes
that edit one disc (x, y, radius), *Add disc* and *Delete disc*. :class:`Obstacles`
holds a tab's discs: each is a translucent cylinder under a transform gizmo
(``scene.add_transform_controls``) that moves only in the plane (x and y arrows and
the xy square; no z, no rotation). Dragging a gizmo, typing into a box, adding or
deleting a disc calls ``changed``, which submits the new inputs (the engine's newest
request wins, as with the sliders). Where a link of the shown arm or of a ghost
passes inside a disc, that part is drawn red over it (:func:`~._discs.inside_pieces`).

The discs are inputs (``Inputs.obstacles``, saved in the session file); they enter
the cost only with the potential ``obstacles`` (:func:`~._discs.cost_arguments`).
"""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Callable, Sequence

import numpy as np
import viser
from numpy.typing import NDArray

from redundancy_lab.core import POTENTIALS

from ._discs import Disc, inside_pieces
from ._model import BOUNDS, Inputs
from ._scene import LINK_HEIGHT, LINK_WIDTH, ArmScene, ribbons
from ._throttle import Throttle

FloatArray = NDArray[np.float64]
RGB = tuple[int, int, int]

MAX_DISCS = int(BOUNDS["obstacles"][1])
"""Most discs a tab holds (the core's and the CLI's limit)."""
NEW_DISC: Disc = (4.5, -1.5, 0.5)
"""Where *Add disc* puts the first disc (each next one 0.6 further along x, wrapping at the grid's edge)."""
DISC_COLOR: RGB = (230, 126, 34)
"""A disc in the cost (potential ``obstacles``)."""
IDLE_COLOR: RGB = (150, 150, 150)
"""A disc drawn but not in the cost (another potential)."""
INSIDE_COLOR: RGB = (255, 0, 0)
"""The parts of links inside a disc (pure red, on a white rim, so it shows on class +1's red arm too)."""
RIM_COLOR: RGB = (255, 255, 255)
"""The rim around the red parts."""
RIM = 0.06
"""How much wider the rim is than the red part [length units]."""
DISC_HEIGHT = 0.04
"""Thickness of a disc in the scene (it lies just under the arm)."""
RED_INTERVAL_S = 0.04
"""Smallest interval between two sends of the red link parts (a drag sends many poses)."""
NONE = "none"
"""Disc dropdown entry when there are no discs."""
DRAG_SAMPLES = 251
"""Sweep samples while a disc is dragged (one disc's potential makes a shot ≈ 4.7x a velocity shot: a
1001-sample sweep of Task 1 took 0.21 s against 0.045 s, ``tests/benchmarks/bench_obstacles.py``);
releasing the disc sweeps with the chosen number."""


def preview_inputs(inputs: Inputs) -> Inputs:
    """The inputs a drag submits: the sweep's samples capped at :data:`DRAG_SAMPLES`."""
    return dataclasses.replace(inputs, samples=min(inputs.samples, DRAG_SAMPLES))


@dataclasses.dataclass(frozen=True)
class ObstacleControls:
    """The potential and the discs (in the Task folder)."""

    potential: viser.GuiDropdownHandle[str]
    """g of the ρ g term: none / manipulability / obstacles."""
    rho: viser.GuiSliderHandle[float]
    """ρ."""
    add: viser.GuiButtonHandle
    """Add a disc."""
    disc: viser.GuiDropdownHandle[str]
    """Which disc the boxes below edit."""
    x: viser.GuiNumberHandle[float]
    """Centre x of that disc."""
    y: viser.GuiNumberHandle[float]
    """Centre y of that disc."""
    radius: viser.GuiSliderHandle[float]
    """Radius of that disc."""
    delete: viser.GuiButtonHandle
    """Delete that disc."""
    table: viser.GuiMarkdownHandle
    """The list of discs."""


def build_obstacle_controls(gui: viser.GuiApi) -> ObstacleControls:
    """The potential, ρ and the sub-folder "Obstacles (discs)" (call inside the Task folder)."""
    potential = gui.add_dropdown(
        "potential",
        tuple(POTENTIALS),
        initial_value="none",
        hint="g of the cost's ρ·g term (eq. 6): manipulability √det(JJᵀ) (ρ < 0 rewards it) or the discs' potential",
    )
    lo, hi = BOUNDS["rho"]
    rho = gui.add_slider("ρ", lo, hi, 0.1, 0.0, hint="weight ρ of the potential term; 0: the velocity cost alone")
    with gui.add_folder("Obstacles (discs)", expand_by_default=False):
        add = gui.add_button("Add disc", hint=f"a disc in the plane (at most {MAX_DISCS}); drag its gizmo in the 3D view")
        disc = gui.add_dropdown("disc", (NONE,), initial_value=NONE, hint="the disc the boxes below edit")
        xlo, xhi = BOUNDS["obstacle_xy"]
        x = gui.add_number("disc x", NEW_DISC[0], min=xlo, max=xhi, step=0.01, disabled=True)
        y = gui.add_number("disc y", NEW_DISC[1], min=xlo, max=xhi, step=0.01, disabled=True)
        rlo, rhi = BOUNDS["obstacle_radius"]
        radius = gui.add_slider("disc radius", rlo, rhi, 0.01, NEW_DISC[2], disabled=True)
        delete = gui.add_button("Delete disc", color="red", disabled=True)
        table = gui.add_markdown("no discs")
    return ObstacleControls(potential=potential, rho=rho, add=add, disc=disc, x=x, y=y, radius=radius, delete=delete, table=table)


def discs_markdown(discs: Sequence[Disc], current: int | None) -> str:
    """The list of discs (plain numbers: nothing from a file reaches it unchecked)."""
    if not discs:
        return "no discs"
    rows = ["| | x | y | radius |", "|---|---|---|---|"]
    for i, (x, y, r) in enumerate(discs):
        mark = "▶" if i == current else ""
        rows.append(f"| {mark}disc {i + 1} | {x:.3f} | {y:.3f} | {r:.3f} |")
    return "\n".join(rows) + f"\n\n{len(discs)} of at most {MAX_DISCS}; drag a disc's gizmo in the 3D view to move it"


class Obstacles:
    """The discs of one tab: controls, scene nodes, the red link parts.

    Args:
        scene: The tab's ``client.scene``.
        arm: The tab's arm scene (its pose and ghost hooks are taken over).
        controls: The handles built by :func:`build_obstacle_controls`.
        changed: Called (from a GUI thread) after the discs, the potential or ρ changed, with
            ``True`` while a disc is being dragged (submit a preview, see :func:`preview_inputs`).
        refused: Shows a one-line message (e.g. a 33rd disc).
    """

    def __init__(
        self,
        scene: viser.SceneApi,
        arm: ArmScene,
        controls: ObstacleControls,
        *,
        changed: Callable[[bool], None],
        refused: Callable[[str], None],
    ) -> None:
        self._scene = scene
        self.controls = controls
        self._changed = changed
        self._refused = refused
        self._lock = threading.RLock()
        self._throttle = Throttle()
        self.discs: list[Disc] = []
        """The discs (x, y, radius), as typed (a bad value is kept so the panel can name it)."""
        self._ids: list[int] = []
        self._next_id = 0
        self._gizmos: dict[int, viser.TransformControlsHandle] = {}
        self._cylinders: dict[int, viser.CylinderHandle] = {}
        self.current: int | None = None
        """Index of the disc the boxes edit."""
        self._joints: FloatArray | None = None
        self._ghosts: FloatArray | None = None
        self._red: dict[str, viser.MeshHandle] = {}
        self.red_pieces: dict[str, int] = {"arm": 0, "ghosts": 0}
        """How many red link parts are drawn on the arm and on the ghosts (for tests)."""
        arm.on_pose = self._on_pose
        arm.on_ghosts = self._on_ghosts
        self._wire()

    # Inputs. -------------------------------------------------------------------------

    def fields(self) -> dict[str, object]:
        """The ``Inputs`` fields the controls and the discs describe."""
        c = self.controls
        with self._lock:
            discs = tuple(self.discs)
        return {"potential": str(c.potential.value), "rho": float(c.rho.value), "obstacles": discs}

    def show(self, inputs: Inputs) -> None:
        """Put loaded inputs in the controls and the scene (no computation is started)."""
        self.controls.potential.value = inputs.potential
        self.controls.rho.value = inputs.rho
        with self._lock:
            for i in list(self._ids):
                self._remove_nodes(i)
            self.discs, self._ids = [], []
            for disc in inputs.obstacles:
                self._append(disc)
            self.current = 0 if self.discs else None
        self._show_list()
        self._recolor()
        self._redraw()

    # GUI. ----------------------------------------------------------------------------

    def _wire(self) -> None:
        c = self.controls

        def user(fn: Callable[[], None]) -> Callable[[viser.GuiEvent], None]:
            def cb(event: viser.GuiEvent) -> None:
                if event.client is not None:
                    fn()

            return cb

        c.potential.on_update(user(self._potential_changed))
        c.rho.on_update(user(self._rho_changed))
        c.add.on_click(user(self.add))
        c.delete.on_click(user(self.delete))
        c.disc.on_update(user(self._pick))
        for box in (c.x, c.y, c.radius):
            box.on_update(user(self._typed))

    def _rho_changed(self) -> None:
        if str(self.controls.potential.value) != "none":  # with no potential ρ is not used: nothing to recompute
            self._changed(False)

    def _potential_changed(self) -> None:
        self._recolor()
        self._changed(False)

    def add(self, disc: Disc | None = None) -> bool:
        """Add a disc (the next default place if none given); False (and a message) beyond :data:`MAX_DISCS`."""
        with self._lock:
            if len(self.discs) >= MAX_DISCS:
                self._refused(f"At most {MAX_DISCS} discs (the solver's limit); delete one first.")
                return False
            if disc is None:
                k = len(self.discs)
                x = NEW_DISC[0] + 0.6 * k
                disc = (round((x + 12.0) % 24.0 - 12.0, 2), NEW_DISC[1], NEW_DISC[2])
            self._append(disc)
            self.current = len(self.discs) - 1
        self._show_list()
        self._redraw()
        self._changed(False)
        return True

    def delete(self) -> None:
        """Delete the disc the boxes edit."""
        with self._lock:
            if self.current is None or not self.discs:
                return
            i = self.current
            self._remove_nodes(self._ids[i])
            del self.discs[i], self._ids[i]
            self.current = None if not self.discs else min(i, len(self.discs) - 1)
        self._show_list()
        self._redraw()
        self._changed(False)

    def move(self, index: int, x: float, y: float, radius: float | None = None, *, preview: bool = False) -> None:
        """Set disc ``index``'s centre (and radius), as a drag or the boxes do.

        ``preview``: a drag is under way (the sweep runs with at most :data:`DRAG_SAMPLES`
        samples; the drag's end submits the full one).
        """
        with self._lock:
            old = self.discs[index]
            new = (float(x), float(y), old[2] if radius is None else float(radius))
            if new == old and preview:
                return
            self.discs[index] = new
            self._place(index)
        self._redraw()
        self._changed(preview)

    def gizmo(self, index: int) -> viser.TransformControlsHandle:
        """The transform gizmo of disc ``index``."""
        with self._lock:
            return self._gizmos[self._ids[index]]

    def _pick(self) -> None:
        value = str(self.controls.disc.value)
        with self._lock:
            self.current = None if value == NONE else int(value.split()[-1]) - 1
        self._show_list()

    def _typed(self) -> None:
        c = self.controls
        with self._lock:
            if self.current is None:
                return
            i = self.current
        self.move(i, float(c.x.value), float(c.y.value), float(c.radius.value))
        self._show_list(boxes=False)

    def _show_list(self, *, boxes: bool = True) -> None:
        c = self.controls
        with self._lock:
            discs, current = list(self.discs), self.current
        options = tuple(f"disc {i + 1}" for i in range(len(discs))) or (NONE,)
        if tuple(c.disc.options) != options:
            c.disc.options = options
        c.disc.value = NONE if current is None else f"disc {current + 1}"
        empty = current is None
        for handle in (c.x, c.y, c.radius, c.delete):
            handle.disabled = empty
        c.add.disabled = len(discs) >= MAX_DISCS
        if boxes and current is not None:
            x, y, r = discs[current]
            c.x.value, c.y.value = x, y
            rlo, rhi = BOUNDS["obstacle_radius"]
            c.radius.value = float(np.clip(r, rlo, rhi))
        c.table.content = discs_markdown(discs, current)

    # Scene. --------------------------------------------------------------------------

    def _append(self, disc: Disc) -> None:
        ident = self._next_id
        self._next_id += 1
        self.discs.append(tuple(float(v) for v in disc))  # type: ignore[arg-type]
        self._ids.append(ident)
        x, y, r = self._drawable(self.discs[-1])
        xlo, xhi = BOUNDS["obstacle_xy"]
        gizmo = self._scene.add_transform_controls(
            f"/obstacles/disc{ident}",
            scale=0.9,
            active_axes=(True, True, False),
            disable_rotations=True,
            translation_limits=((xlo, xhi), (xlo, xhi), (0.0, 0.0)),
            depth_test=False,
            position=(x, y, 0.0),
        )
        cylinder = self._scene.add_cylinder(
            f"/obstacles/disc{ident}/disc",
            radius=r,
            height=DISC_HEIGHT,
            color=self._color(),
            opacity=0.45,
            position=(0.0, 0.0, -0.05),
            cast_shadow=False,
            receive_shadow=False,
        )
        self._gizmos[ident] = gizmo
        self._cylinders[ident] = cylinder

        @gizmo.on_update
        def _(event: viser.TransformControlsEvent) -> None:
            if event.client is None or event.phase == "start":
                return  # the start of a drag is where the disc already is
            with self._lock:
                if ident not in self._ids:
                    return
                i = self._ids.index(ident)
                self.current = i
            pos = event.target.position
            self.move(i, float(pos[0]), float(pos[1]), preview=event.phase == "update")
            self._throttle("list", 0.1, lambda: self._show_list() or True)

        @cylinder.on_click
        def _(event: viser.SceneNodePointerEvent) -> None:
            with self._lock:
                if ident in self._ids:
                    self.current = self._ids.index(ident)
            self._show_list()

    @staticmethod
    def _drawable(disc: Disc) -> Disc:
        """The disc as it can be drawn (a refused value is drawn clipped into its range)."""
        (xlo, xhi), (rlo, rhi) = BOUNDS["obstacle_xy"], BOUNDS["obstacle_radius"]
        x, y, r = (float(np.nan_to_num(v, nan=0.0)) for v in disc)
        return float(np.clip(x, xlo, xhi)), float(np.clip(y, xlo, xhi)), float(np.clip(r if r > 0 else rlo, rlo, rhi))

    def _place(self, index: int) -> None:
        ident = self._ids[index]
        x, y, r = self._drawable(self.discs[index])
        gizmo = self._gizmos[ident]
        if abs(gizmo.position[0] - x) > 1e-9 or abs(gizmo.position[1] - y) > 1e-9:
            gizmo.position = (x, y, 0.0)
        if self._cylinders[ident].radius != r:
            self._cylinders[ident].radius = r

    def _remove_nodes(self, ident: int) -> None:
        gizmo = self._gizmos.pop(ident, None)
        cylinder = self._cylinders.pop(ident, None)
        if cylinder is not None:
            cylinder.remove()
        if gizmo is not None:
            gizmo.remove()

    def _color(self) -> RGB:
        return DISC_COLOR if str(self.controls.potential.value) == "obstacles" else IDLE_COLOR

    def _recolor(self) -> None:
        color = self._color()
        with self._lock:
            for cylinder in self._cylinders.values():
                if tuple(cylinder.color) != color:
                    cylinder.color = color

    # Red link parts. ------------------------------------------------------------------

    def _on_pose(self, joints: FloatArray) -> None:
        self._joints = joints
        if self.discs or self.red_pieces["arm"]:  # no discs, nothing drawn: nothing to do (playback stays cheap)
            self._throttle("arm", RED_INTERVAL_S, lambda: self._draw_red("arm"))

    def _on_ghosts(self, joints: FloatArray | None) -> None:
        self._ghosts = joints
        if self.discs or self.red_pieces["ghosts"]:
            self._throttle("ghosts", RED_INTERVAL_S, lambda: self._draw_red("ghosts"))

    def _redraw(self) -> None:
        self._throttle("arm", RED_INTERVAL_S, lambda: self._draw_red("arm"))
        self._throttle("ghosts", RED_INTERVAL_S, lambda: self._draw_red("ghosts"))

    def _draw_red(self, which: str) -> bool:
        """Draw the parts of the arm (or the ghosts) inside a disc red on a white rim; hide them when there are none."""
        with self._lock:
            discs = [self._drawable(d) for d in self.discs]
            joints = self._joints if which == "arm" else self._ghosts
            pieces = [] if joints is None else inside_pieces(joints, discs)
            self.red_pieces[which] = len(pieces)
            width, z = (LINK_WIDTH * 1.15, LINK_HEIGHT / 2 + 0.02) if which == "arm" else (0.07, 0.005)
            for name, color, w, dz in (
                (f"/obstacles/{which}_rim", RIM_COLOR, width + RIM, 0.0),
                (f"/obstacles/{which}_inside", INSIDE_COLOR, width, 0.005),
            ):
                handle = self._red.get(name)
                if not pieces:
                    if handle is not None and handle.visible:
                        handle.visible = False
                    continue
                vertices, faces = ribbons(pieces, w, z=z + dz)
                if handle is None or handle.faces.shape != faces.shape:
                    if handle is not None:
                        handle.remove()
                    self._red[name] = self._scene.add_mesh_simple(
                        name,
                        vertices,
                        faces,
                        color=color,
                        side="double",
                        flat_shading=True,
                        cast_shadow=False,
                        receive_shadow=False,
                    )
                else:
                    handle.vertices = vertices
                    handle.visible = True
        return True

    def close(self) -> None:
        """Drop pending draws (the tab was closed)."""
        self._throttle.close()
