"""What a newcomer reads: install lines, the version, key descriptions, legends, axes, report.

Each test reads the text or the figure a user sees (the README, the help, an error
message, the problem-file reference, a figure's legend and tick labels, the batch
report) and checks it says what a railway-acoustics engineer expects.
"""

import importlib.util
import re
import sys
import tomllib

import pytest
from conftest import ROOT

from railtune.cli import main
from railtune.core.extras import install_line

README = (ROOT / "README.md").read_text()
PROBLEMS = ROOT / "problems"


def _pages():
    return {"README.md": README, **{p.name: p.read_text() for p in (ROOT / "docs").glob("*.md")}}


# --- install lines and the version --------------------------------------------------------


def test_every_batch_install_line_is_the_one_the_readme_gives(capsys, monkeypatch, tmp_path):
    line = install_line("batch")
    assert line == 'pip install ".[batch]"' and line in README
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
        "optional-dependencies"]
    assert "batch" in extras
    for name, text in _pages().items():  # no other spelling anywhere in the docs
        for found in re.findall(r"`(pip install[^`]*\[batch\][^`]*)`", text):
            assert found == line, (name, found)
    with pytest.raises(SystemExit):
        main(["batch", "--help"])
    assert line in " ".join(capsys.readouterr().out.split())
    # without dask.distributed, --scheduler's error gives the same line
    monkeypatch.setitem(sys.modules, "distributed", None)
    status = main(["batch", str(PROBLEMS / "tuning" / "tune-d595-peak.toml"),
                   "--out", str(tmp_path / "out"), "--scheduler", "tcp://127.0.0.1:1"])
    err = capsys.readouterr().err
    assert status == 2 and line in err, err


def test_version_is_printed_and_listed_in_the_readme(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    declared = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert capsys.readouterr().out.strip() == f"railtune {declared}"
    import railtune

    assert railtune.__version__ == declared  # the fallback of an uninstalled tree agrees
    assert "`railtune --version`" in README


# --- the problem-file reference -------------------------------------------------------------


def test_the_support_keys_say_they_are_per_rail_seat():
    from railtune.problemfile.schema import SCHEMA

    support = {k.name: k.description for k in SCHEMA["support"].keys}
    assert "per half sleeper" in support["ballast_stiffness"]
    assert "per half sleeper" in support["ballast_loss_factor"]
    assert "half a sleeper" in support["sleeper_mass"]
    assert "per rail seat" in support["pad_stiffness"]
    spec = importlib.util.spec_from_file_location(
        "problem_file_reference", ROOT / "docs" / "problem_file_reference.py")
    reference = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(reference)
    page = reference.render()
    row = next(r for r in page.splitlines() if r.startswith("| `ballast_stiffness`"))
    assert "per half sleeper" in row and "N/m" in row
