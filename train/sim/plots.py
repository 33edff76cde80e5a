"""Figures: the arena with a path (the paper's fig:prev results), dynamics, torques, fitness."""

from __future__ import annotations

import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402

from snakeneat.genome_io import write_atomic  # noqa: E402
from snakeneat.train.sim.arena import Layout  # noqa: E402


def save(fig, path: Path) -> None:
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
    save(fig, path)


def fitness_curve(stats: list[dict], path: Path) -> None:
    fig, ax = plt.subplots(figsize=(6, 3.5))
    gens = [r["generation"] for r in stats]
    ax.plot(gens, [r["best_fitness"] for r in stats], label="best")
    ax.plot(gens, [r["mean_fitness"] for r in stats], label="mean")
    ax.set_xlabel("generation")
    ax.set_ylabel("fitness")
    ax.grid(alpha=0.3)
    ax.legend()
    save(fig, path)


def dynamics(traces: dict, path: Path) -> None:
    """fig:dynamics: x(t), y(t), head angle(t) / omega(t), phi0(t), distance to goal(t)."""
    import math
    fig, axes = plt.subplots(2, 3, figsize=(12, 6))
    panels = [("x (m)", lambda t: [p[0] for p in t.head_xy]), ("y (m)", lambda t: [p[1] for p in t.head_xy]),
              ("head angle (deg)", lambda t: [math.degrees(a) for a in t.head_yaw_rad]),
              ("omega (rad/s)", lambda t: t.omega), ("phi0 (rad)", lambda t: t.phi0),
              ("distance to goal (m)", lambda t: t.goal_distance_m)]
    for ax, (label, get) in zip(axes.flat, panels):
        for name, tr in traces.items():
            ax.plot(tr.t_s, get(tr), lw=0.9, label=name)
        ax.set_xlabel("t (s)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=7)
    fig.tight_layout()
    save(fig, path)


def torques(trace, path: Path) -> None:
    """fig:torques: the applied torque of each of the 8 joints."""
    import numpy as np
    tq = np.array(trace.torques_nm)
    fig, axes = plt.subplots(3, 3, figsize=(12, 7), sharex=True)
    for j, ax in enumerate(axes.flat):
        if j >= tq.shape[1]:
            ax.axis("off")
            continue
        ax.plot(trace.t_s, tq[:, j], lw=0.6)
        ax.set_title(f"joint {j + 1}", fontsize=9)
        ax.set_ylabel("torque (N m)")
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    fig.tight_layout()
    save(fig, path)


def snapshots(frames: list, path: Path, count: int = 4) -> None:
    """fig:snaps: ``count`` off-screen frames evenly spread over the episode."""
    if not frames:
        return
    picks = [frames[round(k * (len(frames) - 1) / (count - 1))] for k in range(count)] if len(frames) >= count else frames
    fig, axes = plt.subplots(2, 2, figsize=(10, 7.5))
    for ax, (t, img) in zip(axes.flat, picks):
        ax.imshow(img)
        ax.set_title(f"t = {t:.2f} s", fontsize=9)
        ax.axis("off")
    for ax in list(axes.flat)[len(picks):]:
        ax.axis("off")
    fig.tight_layout()
    save(fig, path)


def layouts_mosaic(results: list[tuple[Layout, list[tuple[float, float]], bool]], path: Path, title: str) -> None:
    """One small arena per layout with the head path, titled by its outcome (generalisation)."""
    n = len(results)
    cols = min(10, n)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(1.5 * cols, 4.2 * rows), squeeze=False)
    for ax in axes.flat[n:]:
        ax.axis("off")
    for ax, (layout, xy, reached) in zip(axes.flat, results):
        draw_arena(ax, layout)
        if xy:
            xs, ys = zip(*xy)
            ax.plot(xs, ys, lw=0.9, color="tab:red" if not reached else "black", zorder=3)
        ax.set_title(f"{layout.name}\n{'goal' if reached else 'no goal'}", fontsize=7,
                     color="black" if reached else "tab:red")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_xlabel("")
        ax.set_ylabel("")
    fig.suptitle(title, fontsize=9)
    save(fig, path)


def collision_map(layout: Layout, hits: dict[str, dict[str, int]], path: Path, title: str = "") -> None:
    """The arena once per controller, each cylinder shaded by the collision events on it
    (``hits``: controller -> {"cylinder 25": 16, ...}) and labelled with their number."""
    fig, axes = plt.subplots(1, len(hits), figsize=(3.2 * len(hits), 9.5), squeeze=False)
    top = max([1] + [n for h in hits.values() for n in h.values()])
    cmap = plt.get_cmap("Reds")
    for ax, (label, h) in zip(axes[0], hits.items()):
        draw_arena(ax, layout)
        for k, (x, y) in enumerate(layout.cylinders):
            n = h.get(f"cylinder {k}", 0)
            ax.add_patch(Circle((x, y), layout.cylinder_radius_m, color=cmap(0.15 + 0.85 * n / top) if n else "0.85",
                                zorder=3))
            if n:
                ax.text(x, y, str(n), ha="center", va="center", fontsize=7, zorder=4,
                        color="white" if n > 0.6 * top else "black")
        walls = sum(n for key, n in h.items() if not key.startswith("cylinder"))
        ax.set_title(f"{label}\n{sum(h.values())} events" + (f" ({walls} on walls)" if walls else ""), fontsize=8)
    fig.suptitle(title, fontsize=9)
    save(fig, path)


def protocol_rates(rows: list[dict], path: Path) -> None:
    """Per protocol condition, one bar per controller: the goal reached (left) and the runs
    that reached it without a collision (right), each with its Wilson 95% interval."""
    import numpy as np

    from snakeneat.train.sim.results import wilson
    conditions = list(dict.fromkeys(r["condition"] for r in rows))
    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    fig, axes = plt.subplots(2, 1, figsize=(max(7.0, 0.45 * len(conditions) * len(controllers) + 2), 6.4), sharex=True)
    width = 0.8 / len(controllers)
    for ax, key, label in ((axes[0], "success", "goal reached"), (axes[1], "collision_free", "reached without a collision")):
        for k, c in enumerate(controllers):
            xs, ys, lo, hi = [], [], [], []
            for i, cond in enumerate(conditions):
                r = next((r for r in rows if r["controller"] == c and r["condition"] == cond), None)
                if r is None:
                    continue
                rate = r[key] / r["episodes"]
                w_lo, w_hi = wilson(r[key], r["episodes"])
                xs.append(i - 0.4 + width * (k + 0.5))
                ys.append(100 * rate)
                lo.append(max(0.0, 100 * (rate - w_lo)))
                hi.append(max(0.0, 100 * (w_hi - rate)))
            ax.bar(xs, ys, width * 0.9, yerr=[lo, hi], capsize=2, label=c)
        ax.set_xticks(np.arange(len(conditions)), conditions, fontsize=8)
        ax.set_ylim(0, 105)
        ax.grid(axis="y", alpha=0.3)
        ax.set_title(f"{label}, % of episodes (95% interval)", fontsize=9)
    axes[0].legend(fontsize=7, loc="lower center", bbox_to_anchor=(0.5, 1.12), ncol=min(4, len(controllers)), frameon=False)
    save(fig, path)


def head_angles(points: dict[float, dict], paper: dict[int, tuple], path: Path) -> None:
    """The head-angle ablation (``ablation.by_angle``'s points): per angle the goal reached
    and the runs that reached it without a collision, pooled over the replicates with their
    Wilson 95% intervals (over episodes) and each replicate's own rate beside them (what the
    training seed moves), and every replicate's collisions a nominal success beside the
    paper's one-start count."""
    from snakeneat.train.sim.results import pooled, wilson
    angles = sorted(points)
    xs = range(len(angles))
    fig, axes = plt.subplots(1, 3, figsize=(12.0, 3.6))
    for ax, which, title in ((axes[0], 0, "goal reached"), (axes[1], 1, "reached without a collision")):
        for k, cond in enumerate(("nominal", "layouts")):
            shift = 0.12 * (2 * k - 1)
            rates, lo, hi = [], [], []
            for a in angles:
                counts = pooled(points[a][cond])
                rate = counts[which] / counts[2]
                w_lo, w_hi = wilson(counts[which], counts[2])
                rates.append(100 * rate)
                lo.append(max(0.0, 100 * (rate - w_lo)))
                hi.append(max(0.0, 100 * (w_hi - rate)))
            per_run = points[angles[0]][cond][0][2]  # every run's protocol has the same episodes
            ax.errorbar([x + shift for x in xs], rates, yerr=[lo, hi], fmt="o", capsize=3, color=f"C{k}",
                        label=f"{cond}, pooled ({per_run} episodes a run)")
            reps = [(x + shift + 0.06, 100 * r[which] / r[2]) for x, a in zip(xs, angles) for r in points[a][cond]]
            ax.plot([x for x, _ in reps], [y for _, y in reps], "_", color=f"C{k}", markersize=7, alpha=0.8,
                    label=f"{cond}, a replicate")
        ax.set_ylim(0, 105)
        ax.set_title(f"{title}, % (95% interval)", fontsize=9)
    axes[0].legend(fontsize=7, loc="lower right")
    ax = axes[2]
    runs = [(x, c) for x, a in zip(xs, angles) for c in points[a]["collisions"] if c is not None]
    ax.plot([x for x, _ in runs], [c for _, c in runs], "o", color="C0", alpha=0.7, label="a replicate (mean of its successes)")
    theirs = [(x, paper[int(a)][0]) for x, a in zip(xs, angles) if float(a).is_integer() and int(a) in paper]
    ax.plot([x for x, _ in theirs], [c for _, c in theirs], "x", color="C3", markersize=9, clip_on=False,
            label="the paper (one start)")
    ax.set_ylim(bottom=0)
    ax.set_title("collisions a nominal success", fontsize=9)
    ax.legend(fontsize=7)
    # the runs an angle pools under its tick: an ablation under way has fewer at its later angles
    ticks = [f"{a:g}\n{n} run{'s' * (n > 1)}" for a, n in ((a, len(points[a]["collisions"])) for a in angles)]
    for ax in axes:
        ax.set_xticks(list(xs), ticks)
        ax.set_xlabel("maximum head angle (deg)")
        ax.grid(axis="y", alpha=0.3)
    save(fig, path)
