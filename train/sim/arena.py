"""Arena layouts: data files, the seeded ``random:SEED`` generator, and a passability check.

A layout is a corridor closed by perimeter walls of cubes, a field of cylinders, a start
pose and a goal beacon. ``load_layout`` accepts a name shipped in ``train/sim/layouts/``
(``paper``), ``random:SEED``, or a path to a user's TOML or JSON file.
"""

from __future__ import annotations

import dataclasses
import json
import math
import random
import tomllib
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np

LAYOUTS_DIR = Path(__file__).parent / "layouts"

# Half the width the undulating body sweeps (about 0.35 m measured at alpha 0.6) plus margin:
# the planner keeps the snake's centreline this far from every obstacle surface.
SWEPT_HALF_WIDTH_M = 0.2
GRID_M = 0.05


class LayoutError(ValueError):
    """A layout file or name is wrong; the message names the problem."""


@dataclasses.dataclass(frozen=True)
class Layout:
    name: str
    start: tuple[float, float]
    start_yaw_deg: float
    goal: tuple[float, float]
    corridor_x: tuple[float, float]
    corridor_y: tuple[float, float]
    wall_cube_m: float
    cylinder_radius_m: float
    cylinder_height_m: float
    goal_radius_m: float
    goal_height_m: float
    cylinders: tuple[tuple[float, float], ...]

    def wall_rects(self) -> list[tuple[float, float, float, float]]:
        """The four perimeter walls as (x0, y0, x1, y1) rectangles, outer corners included."""
        x0, x1 = self.corridor_x
        y0, y1 = self.corridor_y
        t = self.wall_cube_m
        return [
            (x0 - t, y0 - t, x0, y1 + t),  # left
            (x1, y0 - t, x1 + t, y1 + t),  # right
            (x0, y0 - t, x1, y0),          # bottom (behind the start)
            (x0, y1, x1, y1 + t),          # top (behind the goal)
        ]

    def wall_cubes(self) -> list[tuple[float, float, int]]:
        """Centres of the perimeter cubes and the wall (index into ``wall_rects``) each belongs to."""
        cubes = []
        for side, (x0, y0, x1, y1) in enumerate(self.wall_rects()):
            nx = max(1, round((x1 - x0) / self.wall_cube_m))
            ny = max(1, round((y1 - y0) / self.wall_cube_m))
            for i in range(nx):
                for j in range(ny):
                    cubes.append((x0 + (i + 0.5) * (x1 - x0) / nx, y0 + (j + 0.5) * (y1 - y0) / ny, side))
        return cubes

    def circles(self) -> np.ndarray:
        """Every round obstacle as rows (x, y, radius): the cylinders, then the beacon."""
        rows = [(x, y, self.cylinder_radius_m) for x, y in self.cylinders]
        rows.append((self.goal[0], self.goal[1], self.goal_radius_m))
        return np.array(rows, dtype=np.float64)

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["cylinders"] = [list(c) for c in self.cylinders]
        return d


_FIELDS = {f.name for f in dataclasses.fields(Layout)}
_PAIRS = ("start", "goal", "corridor_x", "corridor_y")


def layout_from_dict(data: dict, source: str) -> Layout:
    """Validate a layout mapping; any problem raises ``LayoutError`` naming ``source``."""
    unknown = sorted(set(data) - _FIELDS)
    if unknown:
        raise LayoutError(f"{source}: unknown key '{unknown[0]}'")
    missing = sorted(_FIELDS - set(data) - {"name"})
    if missing:
        raise LayoutError(f"{source}: missing key '{missing[0]}'")
    values: dict[str, Any] = {"name": str(data.get("name", Path(source).stem))}
    try:
        for key in _PAIRS:
            pair = data[key]
            if len(pair) != 2:
                raise LayoutError(f"{source}: '{key}' must be two numbers, not {pair!r}")
            values[key] = (float(pair[0]), float(pair[1]))
        for key in ("start_yaw_deg", "wall_cube_m", "cylinder_radius_m", "cylinder_height_m", "goal_radius_m", "goal_height_m"):
            values[key] = float(data[key])
        cyl = []
        for k, c in enumerate(data["cylinders"]):
            if len(c) != 2:
                raise LayoutError(f"{source}: cylinder {k} must be [x, y], not {c!r}")
            cyl.append((float(c[0]), float(c[1])))
        values["cylinders"] = tuple(cyl)
    except (TypeError, ValueError) as e:
        if isinstance(e, LayoutError):
            raise
        raise LayoutError(f"{source}: a value is not a number ({e})") from None
    layout = Layout(**values)
    _check_geometry(layout, source)
    return layout


def _inside(layout: Layout, x: float, y: float, margin: float) -> bool:
    (x0, x1), (y0, y1) = layout.corridor_x, layout.corridor_y
    return x0 + margin <= x <= x1 - margin and y0 + margin <= y <= y1 - margin


def _check_geometry(layout: Layout, source: str) -> None:
    (x0, x1), (y0, y1) = layout.corridor_x, layout.corridor_y
    if not (x0 < x1 and y0 < y1):
        raise LayoutError(f"{source}: corridor_x and corridor_y must be increasing pairs")
    for key in ("wall_cube_m", "cylinder_radius_m", "cylinder_height_m", "goal_radius_m", "goal_height_m"):
        if getattr(layout, key) <= 0:
            raise LayoutError(f"{source}: '{key}' must be positive")
    if not _inside(layout, *layout.start, 0.0):
        raise LayoutError(f"{source}: start {list(layout.start)} is outside the corridor")
    if not _inside(layout, *layout.goal, 0.0):
        raise LayoutError(f"{source}: goal {list(layout.goal)} is outside the corridor")
    for k, (cx, cy) in enumerate(layout.cylinders):
        if math.hypot(cx - layout.start[0], cy - layout.start[1]) < layout.cylinder_radius_m + 0.15:
            raise LayoutError(f"{source}: cylinder {k} at {[cx, cy]} covers the start")


def check_passable(layout: Layout, half_width_m: float = SWEPT_HALF_WIDTH_M) -> float | None:
    """Plan on an occupancy grid: the length of the shortest free path from start to goal.

    A cell is free when its centre is at least ``half_width_m`` from every cylinder surface
    and wall face. The goal counts as reached within 0.5 m (the evaluation rule). Returns
    ``None`` when the goal cannot be reached.
    """
    (x0, x1), (y0, y1) = layout.corridor_x, layout.corridor_y
    xs = np.arange(x0 + GRID_M / 2, x1, GRID_M)
    ys = np.arange(y0 + GRID_M / 2, y1, GRID_M)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    free = (gx - x0 >= half_width_m) & (x1 - gx >= half_width_m) & (gy - y0 >= half_width_m) & (y1 - gy >= half_width_m)
    for cx, cy in layout.cylinders:
        free &= np.hypot(gx - cx, gy - cy) >= layout.cylinder_radius_m + half_width_m
    near_goal = np.hypot(gx - layout.goal[0], gy - layout.goal[1]) <= 0.5
    i0 = int(np.argmin(np.abs(xs - layout.start[0])))
    j0 = int(np.argmin(np.abs(ys - layout.start[1])))
    if not free[i0, j0]:
        return None
    dist = np.full(free.shape, -1.0)
    dist[i0, j0] = 0.0
    queue = deque([(i0, j0)])
    steps = [(1, 0, 1.0), (-1, 0, 1.0), (0, 1, 1.0), (0, -1, 1.0)]
    while queue:  # BFS on a 4-connected grid: path length in cells, an upper bound in metres
        i, j = queue.popleft()
        if near_goal[i, j]:
            return dist[i, j] * GRID_M
        for di, dj, c in steps:
            a, b = i + di, j + dj
            if 0 <= a < free.shape[0] and 0 <= b < free.shape[1] and free[a, b] and dist[a, b] < 0:
                dist[a, b] = dist[i, j] + c
                queue.append((a, b))
    return None


def straight_line_free(layout: Layout) -> bool:
    """Whether the segment from start to goal misses every cylinder (by the snake's half width)."""
    (sx, sy), (gx, gy) = layout.start, layout.goal
    d = np.array([gx - sx, gy - sy])
    length = float(np.hypot(*d))
    u = d / length
    for cx, cy in layout.cylinders:
        w = np.array([cx - sx, cy - sy])
        t = float(np.clip(w @ u, 0.0, length))
        if np.hypot(*(w - t * u)) < layout.cylinder_radius_m + SWEPT_HALF_WIDTH_M:
            return False
    return True


def generate_random(seed: int, base: Layout | None = None) -> Layout:
    """A layout of the same kind and density as ``paper``: staggered rows with random gaps.

    Rows are 1.5-1.9 m apart; each row's cylinders are spaced so the gaps are 0.55-0.85 m,
    with a random lateral phase, and alternate rows are offset by half a spacing. Layouts
    the planner finds impassable, or with a free straight line, are redrawn from the same
    seed's stream, so ``random:SEED`` is always passable and always the same.
    """
    base = base or load_layout("paper")
    rng = random.Random(seed)
    r = base.cylinder_radius_m
    (x0, x1) = base.corridor_x
    for _ in range(100):
        cylinders = []
        y = base.start[1] + 2.0 + rng.uniform(-0.2, 0.3)
        row = 0
        while y < base.goal[1] - 1.8:
            pitch = 2 * r + rng.uniform(0.65, 0.95)
            phase = (rng.uniform(0, pitch) + (pitch / 2 if row % 2 else 0.0)) % pitch
            x = x0 - r + phase
            while x <= x1 + r * 0.5:
                if x0 - r * 0.5 <= x <= x1 + r * 0.5:
                    cylinders.append((round(x, 3), round(y, 3)))
                x += pitch
            y += rng.uniform(1.5, 1.9)
            row += 1
        layout = dataclasses.replace(base, name=f"random:{seed}", cylinders=tuple(cylinders))
        if check_passable(layout) is not None and not straight_line_free(layout):
            return layout
    raise LayoutError(f"random:{seed}: no passable layout found in 100 draws")


def load_layout(spec: str) -> Layout:
    """``paper`` (or another shipped name), ``random:SEED``, or a path to a .toml/.json file."""
    if spec.startswith("random:"):
        try:
            seed = int(spec.split(":", 1)[1])
        except ValueError:
            raise LayoutError(f"'{spec}': random layouts are named random:SEED with an integer SEED") from None
        return generate_random(seed)
    shipped = LAYOUTS_DIR / f"{spec}.toml"
    path = shipped if shipped.is_file() else Path(spec)
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in LAYOUTS_DIR.glob("*.toml")))
        raise LayoutError(f"'{spec}': no such layout file (shipped: {known}; or random:SEED)")
    text = path.read_text()
    try:
        data = json.loads(text) if path.suffix == ".json" else tomllib.loads(text)
    except (json.JSONDecodeError, tomllib.TOMLDecodeError) as e:
        raise LayoutError(f"{path}: not valid {'JSON' if path.suffix == '.json' else 'TOML'}: {e}") from None
    if not isinstance(data, dict):
        raise LayoutError(f"{path}: a layout must be a table/object")
    return layout_from_dict(data, str(path))


def parse_arena_list(spec: str) -> list[Layout]:
    """``paper,random:101-104`` to a list of layouts (ranges expand over seeds)."""
    layouts: list[Layout] = []
    for part in spec.split(","):
        part = part.strip()
        if part.startswith("random:") and "-" in part[7:]:
            lo, hi = part[7:].split("-", 1)
            try:
                seeds = range(int(lo), int(hi) + 1)
            except ValueError:
                raise LayoutError(f"'{part}': a seed range is random:LO-HI") from None
            layouts.extend(generate_random(s) for s in seeds)
        else:
            layouts.append(load_layout(part))
    return layouts
