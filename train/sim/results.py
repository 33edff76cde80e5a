"""The paper's quantitative table (tab:quantitative), with this project's measured rows."""

from __future__ import annotations

import math
import statistics

Z95 = 1.959963984540054


def pooled(replicates: list[tuple[int, ...]]) -> tuple[int, ...]:
    """Counts of several runs summed field by field: (successes, clean ones, episodes) of
    each replicate -> of all of them."""
    return tuple(sum(col) for col in zip(*replicates))


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of k successes in n trials."""
    if n == 0:
        return 0.0, 1.0
    p = k / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)

# Table III of the paper, as reported there (not measured here).
PAPER_ROWS = [
    ("NEAT (paper)", 16.64, 3, 19.12, 4897),
    ("CBRL (paper)", 23.10, 2, 71.51, 18308),
    ("MFRL (paper)", 52.41, 10, None, None),
    ("DLDC (paper)", 52.95, 8, None, None),
]


def _cell(v, fmt):
    return "-" if v is None else fmt.format(v)


def measured_row(label: str, runs: list[dict], size: dict | None) -> str:
    reached = sum(r["reached_goal"] for r in runs)
    rt = [r["routing_time_10ms_s"] for r in runs if r["reached_goal"]]  # a time to the goal needs the goal
    col = [r["collisions"] for r in runs]
    spread = lambda xs: f" +- {statistics.pstdev(xs):.2f}" if len(xs) > 1 else ""  # noqa: E731
    routing = f"{statistics.fmean(rt):.2f}{spread(rt)}" if rt else "- (not reached)"
    return (f"| {label} | {routing} | {statistics.fmean(col):.1f}{spread(col)} | "
            f"{_cell(size and size['size_kb'], '{:.2f}')} | {_cell(size and size['parameters'], '{}')} | "
            f"{reached}/{len(runs)} ({_interval(reached, len(runs))}) | measured |")


def _interval(k: int, n: int) -> str:
    lo, hi = wilson(k, n)
    return f"95%: {100 * lo:.0f}-{100 * hi:.0f}%"


def table(measured: list[tuple[str, list[dict], dict | None]], arena: str, runs: int, command: str) -> str:
    lines = [
        f"# Results in `{arena}`",
        "",
        f"Made by `{command}`. Measured rows: mean (+- population standard deviation) over {runs} run(s); "
        "routing time is steps x 10 ms (the paper's normalisation), over the runs that reached the goal; collisions are collision events "
        "(docs/ARCHITECTURE.md); size counts enabled weights, biases and responses at 4 bytes.",
        "Rows marked *reported* are the paper's Table III, not measured here.",
        "",
        "| method | routing time (s) | collisions | size (KB) | parameters | goal reached | source |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    lines += [measured_row(label, rs, size) for label, rs, size in measured]
    for name, rt, col, kb, params in PAPER_ROWS:
        lines.append(f"| {name} | {rt:.2f} | {col} | {_cell(kb, '{:.2f}')} | {_cell(params, '{}')} | - | reported |")
    return "\n".join(lines) + "\n"
