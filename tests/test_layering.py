"""The architecture is checked, not described: layers import downwards, no import cycles.

The layers contract lives in ``pyproject.toml`` ([tool.importlinter]) and is run
here through import-linter; grimp's graph (which sees function-level imports as
well as module-level ones) is searched for cycles.  Both checks are shown to
fail on a copy of the package with a deliberate breakage.
"""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

CHECK = """
import subprocess, sys
from pathlib import Path
import grimp

graph = grimp.build_graph("railtune")
modules = sorted(graph.modules)
index = {m: i for i, m in enumerate(modules)}
# Tarjan's strongly connected components: any component of two or more modules is a cycle
order, low, on, stack, cycles = {}, {}, set(), [], []
def visit(m):
    order[m] = low[m] = len(order)
    stack.append(m); on.add(m)
    for n in graph.find_modules_directly_imported_by(m):
        if n not in order:
            visit(n)
            low[m] = min(low[m], low[n])
        elif n in on:
            low[m] = min(low[m], order[n])
    if low[m] == order[m]:
        comp = []
        while True:
            n = stack.pop(); on.discard(n); comp.append(n)
            if n == m:
                break
        if len(comp) > 1:
            cycles.append(sorted(comp))
sys.setrecursionlimit(10000)
for m in modules:
    if m not in order:
        visit(m)
for c in cycles:
    print("import cycle:", " <-> ".join(c))
# import-linter's public interface is its command, run from this interpreter's environment
lint = Path(sys.executable).with_name("lint-imports")
run = subprocess.run([str(lint), "--config", "pyproject.toml", "--no-cache"],
                     capture_output=True, text=True)
print(run.stdout + run.stderr)
layers = run.returncode
print("layers exit status", layers)
sys.exit(1 if cycles or layers else 0)
"""


def _check(root: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", CHECK], cwd=root, capture_output=True,
                          text=True, env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin"},
                          timeout=300)


@pytest.fixture
def copy(tmp_path: Path) -> Path:
    shutil.copytree(ROOT / "railtune", tmp_path / "railtune",
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    return tmp_path


def test_layers_and_no_cycles():
    proc = _check(ROOT)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "layers exit status 0" in proc.stdout


@pytest.mark.parametrize(("module", "planted"), [
    # an upward import at function level: the model calling the tuning
    ("model.rail", "from railtune.tuning.solve import solve as planted"),
    # calibration and tuning stand side by side on optim: neither borrows from the other
    ("calibration.fit", "from railtune.tuning.spec import SolverOptions as planted"),
    # the optimisation layer knows no track: only core sits below it
    ("optim.variables", "from railtune.model.track import Track as planted"),
], ids=["upward", "sibling", "optim-on-model"])
def test_a_planted_import_breaks_the_layers(copy: Path, module: str, planted: str):
    path = copy / "railtune" / Path(*module.split(".")).with_suffix(".py")
    path.write_text(path.read_text() + f"\n\ndef _planted():\n    {planted}\n\n"
                    f"    return planted\n")
    proc = _check(copy)
    assert proc.returncode == 1
    assert "layers exit status 1" in proc.stdout and f"railtune.{module}" in proc.stdout


def test_cycle_inside_a_layer_is_found(copy: Path):
    bands = copy / "railtune" / "analysis" / "bands.py"
    bands.write_text(bands.read_text() + "\n\ndef _cycle():\n"
                     "    from railtune.analysis import decay\n\n    return decay\n")
    proc = _check(copy)
    assert proc.returncode == 1
    assert "import cycle:" in proc.stdout and "railtune.analysis.bands" in proc.stdout
