"""One source for the bus: every identifier, length, segment count and state value of the
Python side and the firmware comes from snakeneat/snake_bus.dbc, and nothing retypes them."""

import re

from conftest import ROOT
from snakeneat import bus
from snakeneat.export.bus_codec import generate_codec

GENERATED = ROOT / "firmware" / "generated"


def _macros(text: str) -> dict[str, int]:
    return {m.group(1): int(m.group(2), 0) for m in re.finditer(r"#define (SNAKE_BUS_\w+) \((0x[0-9a-f]+|\d+)u?\)", text)}


def test_python_constants_are_the_dbc_and_the_generated_codec():
    db = bus.database()
    macros = _macros((GENERATED / "snake_bus.h").read_text()) | _macros((GENERATED / "snake_bus_layout.h").read_text())
    for m in db.messages:
        assert getattr(bus, m.name) == m.frame_id == macros[f"SNAKE_BUS_{m.name}_FRAME_ID"]
        assert macros[f"SNAKE_BUS_{m.name}_LENGTH"] == m.length
    assert bus.SEGMENTS == macros["SNAKE_BUS_LIDAR_SEGMENTS"] == 40
    assert bus.RANGES_PER_SEGMENT == macros["SNAKE_BUS_LIDAR_RANGES_PER_SEGMENT"] == 3
    for label in ("running", "holding", "safe_stop", "estop"):
        assert getattr(bus, f"STATE_{label.upper()}") == macros[f"SNAKE_BUS_CTRL_STATUS_STATE_{label.upper()}_CHOICE"]
    assert bus.TICK_FLAG_EPISODE_START == macros["SNAKE_BUS_SIM_TICK_FLAGS_EPISODE_START_CHOICE"]


def test_committed_codec_is_a_fresh_generation():
    for name, text in generate_codec().items():
        assert (GENERATED / name).read_text() == text, name


def test_no_identifier_is_typed_outside_the_dbc():
    ids = {m.frame_id for m in bus.database().messages}
    literal = re.compile(r"0x0*([0-9a-fA-F]+)[uU]?\b")
    sources = [p for d in ("train", "export", "hil_sim", "bench", "snakeneat", "firmware/core", "firmware/port", "firmware/tests")
               for p in (ROOT / d).rglob("*") if p.suffix in (".py", ".c", ".h", ".j2")]
    assert len(sources) > 40
    for path in sources:
        for n, line in enumerate(path.read_text().splitlines(), 1):
            for m in literal.finditer(line):
                assert int(m.group(1), 16) not in ids, f"{path.relative_to(ROOT)}:{n}: {line.strip()}"


def test_struct_layouts_pack_and_unpack_as_cantools():
    """The harness's precompiled struct layouts (bus.layout) give cantools' bytes for every
    message, from the DBC alone, over random raw values to each signal's limits."""
    import random

    import pytest

    rng = random.Random(14)
    for m in bus.database().messages:
        layout = bus.layout(m.name)
        assert layout.frame_id == m.frame_id and layout.length == m.length
        assert sorted(layout.signals) == sorted(s.name for s in m.signals)
        for _ in range(500):
            raw = {s.name: rng.randint(-(1 << s.length - 1), (1 << s.length - 1) - 1) if s.is_signed
                   else rng.randint(0, (1 << s.length) - 1) for s in m.signals}
            data = layout.pack(**raw)
            assert data == m.encode(raw, scaling=False, strict=False), (m.name, raw)
            assert layout.unpack(data) == m.decode(data, scaling=False, decode_choices=False)
        with pytest.raises(ValueError):
            layout.unpack(bytes(m.length + 1))
    import numpy as np

    for m in bus.database().messages:  # the numpy record of each payload: the same bytes
        layout = bus.layout(m.name)
        rows = [{s.name: k + i for i, s in enumerate(m.signals)} for k in range(3)]
        arr = np.zeros(3, dtype=layout.dtype())
        for name in layout.signals:
            arr[name] = [r[name] for r in rows]
        assert arr.tobytes() == b"".join(layout.pack(**r) for r in rows), m.name
