"""Figures: the arena with a path (the paper's fig:prev results), dynamics, torques, fitness."""

from __future__ import annotations

import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402

from snakeneat.train.arena import Layout  # noqa: E402
from snakeneat.train.genome_io import write_atomic  # noqa: E402


def _save(fig, path: Path) -> None:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight", metadata={"Software": None})
    plt.close(fig)
    write_atomic(path, buf.getvalue())


def draw_arena(ax, layout: Layout) -> None:
    for x0, y0, x1, y1 in layout.wall_rects():
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color="0.75", zorder=1))
    for x, y in layout.cylinders:
        ax.add_patch(Circle((x, y), layout.cylinder_radius_m, color="tab:blue", alpha=0.8, zorder=2))
    ax.add_patch(Circle(layout.goal, layout.goal_radius_m, color="tab:green", zorder=2))
    (x0, x1), (y0, y1) = layout.corridor_x, layout.corridor_y
    t = layout.wall_cube_m
    ax.set_xlim(x0 - t, x1 + t)
    ax.set_ylim(y0 - t, y1 + t)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def trajectory(layout: Layout, paths: dict[str, list[tuple[float, float]]], path: Path, title: str = "") -> None:
    """Arena, obstacles and one head path per entry; x marks the start, a dot the end."""
    fig, ax = plt.subplots(figsize=(3.2, 9.5))
    draw_arena(ax, layout)
    for k, (label, xy) in enumerate(paths.items()):
        xs, ys = zip(*xy) if xy else ((), ())
        line, = ax.plot(xs, ys, lw=1.2, label=label, zorder=3)
        ax.plot(*layout.start, marker="x", color="red", ms=8, zorder=4)
        if xy:
            ax.plot(xs[-1], ys[-1], marker="o", color=line.get_color(), ms=6, zorder=4)
    ax.legend(loc="upper left", fontsize=7, bbox_to_anchor=(0, -0.06))
    ax.set_title(title or layout.name, fontsize=9)
    _save(fig, path)


def fitness_curve(stats: list[dict], path: Path) -> None:
    fig, ax = plt.subplots(figsize=(6, 3.5))
    gens = [r["generation"] for r in stats]
    ax.plot(gens, [r["best_fitness"] for r in stats], label="best")
    ax.plot(gens, [r["mean_fitness"] for r in stats], label="mean")
    ax.set_xlabel("generation")
    ax.set_ylabel("fitness")
    ax.grid(alpha=0.3)
    ax.legend()
    _save(fig, path)
