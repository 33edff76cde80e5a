"""The data flow is visible in the imports: one way from training and the harness to the
exporter and the shared contract, none back (docs/ARCHITECTURE.md)."""

import ast

from conftest import ROOT

# package folder -> the snakeneat packages its modules may import
ALLOWED = {
    "snakeneat": {"snakeneat"},  # the shared contract, bus, task, genome files, NEAT configs
    "export": {"snakeneat", "snakeneat.export"},
    "train/sim": {"snakeneat", "snakeneat.train.sim", "snakeneat.export"},
    "hil_sim": {"snakeneat", "snakeneat.export", "snakeneat.train.sim", "snakeneat.hil_sim", "snakeneat.bench"},
}


def _imports(path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("snakeneat"):
            yield node.module, [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("snakeneat"):
                    yield a.name, []


def _package(module: str, names: list[str]) -> set[str]:
    """The snakeneat package(s) an import reaches: ``from snakeneat.train import sim`` is
    the simulator, ``from snakeneat import contract`` the shared package."""
    parts = module.split(".")
    known = ("snakeneat.train.sim", "snakeneat.train", "snakeneat.export", "snakeneat.hil_sim", "snakeneat.bench")
    full = [module + "." + n for n in names] if module in ("snakeneat", "snakeneat.train") else [module]
    out = set()
    for f in full:
        out.add(next((k for k in known if f == k or f.startswith(k + ".")), "snakeneat"))
    assert parts[0] == "snakeneat"
    return out


def test_imports_run_one_way():
    checked = 0
    for folder, allowed in ALLOWED.items():
        files = [p for p in (ROOT / folder).glob("*.py")]
        assert files, folder
        for path in files:
            for module, names in _imports(path):
                reached = _package(module, names)
                assert reached <= allowed, f"{path.relative_to(ROOT)} imports {module} {names}: {reached - allowed}"
                checked += 1
    assert checked > 50
