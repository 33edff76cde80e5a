"""snake-bench: side-by-side benchmarks of the toolkit's pieces (JSON with --json)."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]  # the project root: models/, firmware/
