"""The docs: the schema's reference, real commands, the recorded benchmark figures, strict build."""

from __future__ import annotations

import importlib.util
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

import railtune
from railtune.cli import _parser, main
from railtune.model.dampers import DAMPER_MODELS
from railtune.problemfile.schema import SCHEMA, Section

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"


def _reference_module():
    spec = importlib.util.spec_from_file_location(
        "problem_file_reference", DOCS / "problem_file_reference.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _sections(page: str) -> dict[str, str]:
    """Return the page's level-2 sections by heading."""
    parts = re.split(r"^## (.+)$", page, flags=re.MULTILINE)
    return dict(zip(parts[1::2], parts[2::2], strict=True))


def _table_keys(text: str) -> list[str]:
    """Return the keys of the table rows in ``text`` (the first column, in backticks)."""
    return re.findall(r"^\| `([^`]+)` \|", text, flags=re.MULTILINE)


def _heading(section: Section) -> str:
    return "Top level (outside any table)" if not section.name else f"`{section.title}`"


def test_problem_file_reference_lists_every_section_and_key():
    page = _reference_module().render()
    sections = _sections(page)
    for section in SCHEMA.values():
        heading = _heading(section)
        assert heading in sections, f"section {heading} missing from the reference"
        keys = _table_keys(sections[heading].split("### ")[0])
        assert keys == [k.name for k in section.keys], heading


def test_problem_file_reference_lists_every_damper_model():
    damper = _sections(_reference_module().render())["`[damper]`"]
    for name in DAMPER_MODELS:
        assert f'`model = "{name}"`' in damper, name


def test_problem_file_reference_shows_units_and_defaults():
    rail = _sections(_reference_module().render())["`[rail]`"]
    row = next(line for line in rail.splitlines() if line.startswith("| `mass_per_length` |"))
    assert "kg/m" in row and "required" in row
    row = next(line for line in rail.splitlines() if line.startswith("| `theory` |"))
    assert '`"timoshenko"`' in row and '`"euler-bernoulli"`' in row


def test_api_reference_covers_the_public_names():
    page = _reference_module().render_api()
    blocks = set(re.findall(r"^::: (\S+)$", page, flags=re.MULTILINE))
    public = {f"{railtune._EXPORTS[n]}.{n}" for n in railtune.__all__ if n in railtune._EXPORTS}
    assert blocks == public
    assert set(railtune.__all__) - set(railtune._EXPORTS) <= {"__version__"}


def _blocks(text: str, language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", text, flags=re.S)


def _pages() -> dict[str, str]:
    pages = {p.name: p.read_text() for p in sorted(DOCS.glob("*.md"))}
    return {"README.md": (ROOT / "README.md").read_text(), **pages}


def test_every_command_in_the_docs_is_accepted_and_names_real_files():
    parser = _parser()
    seen = 0
    for name, text in _pages().items():
        for block in _blocks(text, "sh"):
            written: set[str] = set()  # what an earlier line of the block writes
            for line in block.splitlines():
                if not line.startswith("railtune "):
                    continue
                argv = shlex.split(line)[1:]
                try:
                    args = parser.parse_args(argv)
                except SystemExit:
                    pytest.fail(f"{name}: the command line refuses {line!r}")
                inputs = [a for a in argv if a.endswith(".toml") or a.startswith("problems")]
                inputs = [a for a in inputs if a not in written and argv[argv.index(a) - 1]
                          not in ("--out", "--plot", "--json")]
                missing = [a for a in inputs if not (ROOT / a).exists()]
                assert missing == [], f"{name}: {line!r} names missing {missing}"
                written |= {argv[i + 1] for i, a in enumerate(argv) if a == "--out"}
                assert args.command
                seen += 1
    assert seen >= 8


def test_the_guide_shows_what_calibrate_prints(capsys, monkeypatch):
    guide = (DOCS / "guide.md").read_text()
    shown = re.search(r"The first prints\n\n```\n(.*?)```", guide, re.S).group(1)
    monkeypatch.chdir(ROOT)
    assert main(["calibrate", "problems/calibration/site-a.toml"]) == 0  # no file written

    def timeless(text):
        return re.sub(r"start\(s\), [\d.]+ s", "start(s), T s", text).splitlines()

    expected = [line for line in timeless(shown) if not line.startswith("wrote ")]
    assert timeless(capsys.readouterr().out) == expected


def test_the_guide_shows_what_noise_prints_for_rail_sleepers_and_wheel(capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    assert main(["noise", "problems/paper-d595-noise-total.toml"]) == 0
    printed = capsys.readouterr().out
    rows = []
    for speed, table in re.findall(r"^(\d+) km/h .*?\n(.*?)(?=^\d+ km/h|\Z)", printed,
                                   flags=re.S | re.M):
        part = {line.split()[0]: line.split()[1:] for line in table.splitlines()[1:]}
        rail, sleeper, wheel, total = (part[s] for s in ("rail", "sleeper", "wheel", "total"))
        rows.append(f"| {speed} km/h | {rail[0]} → {rail[1]} ({rail[2]}) | {sleeper[0]} → "
                    f"{sleeper[1]} | {wheel[0]} | **{total[0]} → {total[1]} ({total[2]})** | "
                    f"{rail[3][:-1]} % |".replace("-", "−"))
    guide = (DOCS / "guide.md").read_text()
    assert len(rows) == 3 and [r for r in rows if r not in guide] == []


_NUMBER = re.compile(r"\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def _quoted(block: str) -> list[str]:
    """Return the numbers a block quotes: in bold, and in the body rows of its tables."""
    rows = [line for line in block.splitlines() if line.startswith("|")][2:]
    bold = re.findall(r"\*\*(.+?)\*\*", block, flags=re.S)
    return _NUMBER.findall(" ".join([*bold, *rows]))


def test_every_benchmark_figure_quoted_is_the_recorded_one():
    page = (DOCS / "benchmarks.md").read_text()
    results = ROOT / "benchmarks" / "results"
    checked = 0
    for section in re.split(r"^## ", page, flags=re.MULTILINE)[1:]:
        source = None
        for block in section.split("\n\n"):
            named = re.findall(r"\(benchmarks/results/([\w.]+)\)", block)
            if named and (source is None or "source" in block.lower()):
                source = named[0]
            numbers = _quoted(block)
            if not numbers:
                continue
            assert source is not None, f"figures quoted without a source: {block[:80]!r}"
            recorded = set(_NUMBER.findall((results / source).read_text()))
            absent = sorted(set(numbers) - recorded)
            assert absent == [], f"{source}: {absent} quoted in {block[:80]!r}"
            checked += len(numbers)
    assert checked > 200


_TOOLS = ("mkdocs", "material", "mkdocstrings", "mkdocstrings_handlers.python")


def _missing_tool() -> str | None:
    for name in _TOOLS:
        try:
            found = importlib.util.find_spec(name)
        except ModuleNotFoundError:
            found = None
        if found is None:
            return name
    return None


@pytest.mark.slow
@pytest.mark.skipif(_missing_tool() is not None,
                    reason=f"the docs tools are not installed (pip install -e \".[docs]\"; "
                           f"missing {_missing_tool()})")
def test_docs_build_strictly(tmp_path):
    site = tmp_path / "site"
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(ROOT / "mkdocs.yml"),
         "-d", str(site)],
        cwd=ROOT, capture_output=True, text=True, timeout=300,
        env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert done.returncode == 0, done.stderr
    assert (site / "problem-file" / "index.html").is_file()
    assert (site / "api" / "index.html").is_file()
    assert not (site / "hooks.py").exists()
