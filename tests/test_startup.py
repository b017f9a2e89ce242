"""Start-up: each command imports what it needs, and the lazy public names still work.

Every check runs in a fresh interpreter (imports are per process) and reads
``sys.modules`` after the command: no timing assertions.
"""

import ast
import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import railtune
from benchmarks import bench_startup
from railtune.cli import BLAS_THREAD_VARIABLES

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"

SOLVER_PACKAGES = ("casadi", "cvxpy", "clarabel", "matplotlib", "dask", "distributed")

PROBE = """
import json, sys
from railtune.cli import main
status = main(sys.argv[1:])
print(json.dumps({"status": status, "modules": sorted(sys.modules)}))
"""


def _fresh(code: str, *args: str, **env_vars: str) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in BLAS_THREAD_VARIABLES}
    env.update(PYTHONPATH=str(ROOT), MPLBACKEND="Agg", **env_vars)
    return subprocess.run([sys.executable, "-c", code, *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=300)


def _command(*args: str) -> tuple[int, set[str], str]:
    """Run ``railtune ARGS`` in a fresh interpreter; return status, modules and output."""
    proc = _fresh(PROBE, *args)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    *output, record = proc.stdout.strip().splitlines()
    probe = json.loads(record)
    return probe["status"], set(probe["modules"]), "\n".join(output)


def _loaded(modules: set[str], packages) -> list[str]:
    return sorted(p for p in packages if p in modules)


def test_import_railtune_loads_no_numerical_package():
    proc = _fresh("import json, sys, railtune; print(json.dumps(sorted(sys.modules)))")
    modules = set(json.loads(proc.stdout))
    assert _loaded(modules, ("numpy", "scipy", *SOLVER_PACKAGES)) == []


def test_help_loads_no_numpy():
    proc = _fresh("import sys\nfrom railtune.cli import main\ntry:\n    main(['--help'])\n"
                  "except SystemExit:\n    pass\nprint('numpy' in sys.modules)")
    assert proc.stdout.strip().splitlines()[-1] == "False"


@pytest.mark.parametrize("args", [
    ("receptance", "paper-d595-damped.toml"),
    ("decay-rate", "paper-d595-decay-rate.toml"),
    ("bloch", "paper-d595-damped.toml"),
])
def test_analysis_commands_load_no_solver(args):
    command, problem = args
    status, modules, output = _command(command, str(PROBLEMS / problem))
    assert status == 0 and output.startswith("paper-d595")
    assert _loaded(modules, SOLVER_PACKAGES) == []


def test_decay_rate_loads_no_scipy():
    _, modules, _ = _command("decay-rate", str(PROBLEMS / "paper-d595-decay-rate.toml"))
    assert "scipy" not in modules


def test_solve_still_solves_and_loads_no_plotting(tmp_path):
    out = tmp_path / "result.json"
    status, modules, output = _command("solve", str(PROBLEMS / "tuning" / "tune-d595-peak.toml"),
                                       "--out", str(out))
    assert status == 0 and "tune-d595-peak: optimal" in output
    assert json.loads(out.read_text())["status"] == "optimal"
    assert {"casadi", "cvxpy"} <= modules
    assert _loaded(modules, ("matplotlib", "dask", "distributed")) == []


def test_plot_loads_matplotlib(tmp_path):
    _, modules, _ = _command("receptance", str(PROBLEMS / "paper-d595-damped.toml"),
                             "--plot", str(tmp_path / "r.png"))
    assert "matplotlib" in modules and (tmp_path / "r.png").stat().st_size > 0


THREADS_AFTER_MAIN = """
import json, os, sys
{before}
from railtune.cli import main
main(["decay-rate", sys.argv[1]])
print(json.dumps({{name: os.environ.get(name) for name in {names!r}}}))
"""


def _threads_after_main(before: str = "", **env_vars: str) -> dict:
    code = THREADS_AFTER_MAIN.format(before=before, names=BLAS_THREAD_VARIABLES)
    proc = _fresh(code, str(PROBLEMS / "paper-d595-decay-rate.toml"), **env_vars)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_command_line_holds_blas_to_one_thread():
    assert _threads_after_main() == dict.fromkeys(BLAS_THREAD_VARIABLES, "1")


def test_command_line_keeps_the_users_thread_counts():
    threads = _threads_after_main(OPENBLAS_NUM_THREADS="2")
    assert threads == {"OPENBLAS_NUM_THREADS": "2", "OMP_NUM_THREADS": "1",
                       "MKL_NUM_THREADS": "1"}


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads /proc (Linux)")
def test_blas_starts_no_thread_pool_under_the_command_line():
    code = ("import re, sys\nfrom railtune.cli import main\nmain(['decay-rate', sys.argv[1]])\n"
            "print(re.search(r'Threads:\\s+(\\d+)', open('/proc/self/status').read()).group(1))")
    proc = _fresh(code, str(PROBLEMS / "paper-d595-decay-rate.toml"))
    assert proc.stdout.strip().splitlines()[-1] == "1"  # OpenBLAS adds a thread per extra core


def test_main_called_after_numpy_leaves_the_environment_alone():
    assert _threads_after_main(before="import numpy") == dict.fromkeys(BLAS_THREAD_VARIABLES)


def test_public_names_resolve_to_their_modules():
    from railtune.optim.status import Status
    from railtune.tuning.solve import SolveResult, solve

    assert railtune.solve is solve
    assert railtune.SolveResult is SolveResult
    assert railtune.Status is Status
    for name, module in railtune._EXPORTS.items():
        assert getattr(railtune, name) is getattr(importlib.import_module(module), name), name


def test_all_lists_every_export_and_dir_shows_them():
    assert set(railtune.__all__) == {*railtune._EXPORTS, "__version__"}
    assert len(railtune.__all__) == len(set(railtune.__all__))
    assert set(railtune.__all__) <= set(dir(railtune))
    namespace: dict = {}
    exec("from railtune import *", namespace)
    assert {"solve", "Status", "SolveResult", "receptance"} <= set(namespace)


def test_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="'railtune' has no attribute 'sovle'"):
        railtune.sovle  # noqa: B018
    assert not hasattr(railtune, "sovle")


def test_static_imports_match_the_lazy_table():
    """The TYPE_CHECKING imports static tools read name the same modules as the table."""
    tree = ast.parse((ROOT / "railtune" / "__init__.py").read_text())
    block = next(node for node in tree.body if isinstance(node, ast.If)
                 and isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING")
    static = {alias.name: node.module for node in block.body
              for alias in node.names}
    assert static == railtune._EXPORTS


@pytest.mark.slow
def test_startup_benchmark_quick(tmp_path):
    figures = bench_startup.main(["--quick", "--out-dir", str(tmp_path)])
    text = (tmp_path / "startup.md").read_text()
    assert "`railtune --help`" in text and "`railtune receptance" in text
    help_run, receptance_run = (figures["results"]["now"][c] for c in ("--help", "receptance"))
    assert "numpy" not in help_run["packages"]
    assert "numpy" in receptance_run["packages"]
    assert receptance_run["modules"] > help_run["modules"] > 0
