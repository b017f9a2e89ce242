"""The README and the user guide as a new user reads them: complete, in step with the program."""

import re
import tomllib

import pytest
from conftest import ROOT

from railtune.cli import _parser, main
from railtune.model.dampers import DAMPER_MODELS

README = (ROOT / "README.md").read_text()
GUIDE = (ROOT / "docs" / "guide.md").read_text()


def _cells(line):
    """Return the cells of a Markdown table row (escaped pipes stay in their cell)."""
    return [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]


def _table_after(header, text=README):
    lines = text.splitlines()
    start = lines.index(header)
    rows = []
    for line in lines[start:]:
        if not line.strip():
            break
        rows.append(line)
    return rows


def _subcommands():
    parser = _parser()
    action = next(a for a in parser._actions if a.dest == "command")
    return action.choices


def test_the_paper_is_cited_by_title_and_authors_not_by_a_path():
    assert "../shared" not in README and "shared/paper" not in README
    flat = " ".join(README.split())
    assert "*Rail damper parameters' effect on the frequency response function of the rail*" in flat
    assert "D. Fologea, T. Mazilu and I.-I. Apostol" in flat


@pytest.mark.parametrize("page", ["README", "guide"])
def test_the_command_table_is_one_table_with_a_row_per_command(page):
    # the README's table says what each command does; the guide's gives its options and outputs
    rows = _table_after("| command | does |", README if page == "README" else GUIDE)
    assert all(r.startswith("|") and r.rstrip().endswith("|") for r in rows)
    assert {len(_cells(r)) for r in rows} == {2}
    commands = [re.match(r"`railtune ([a-z-]+)", _cells(r)[0]).group(1) for r in rows[2:]]
    assert sorted(commands) == sorted(_subcommands())


def test_every_shipped_problem_file_is_listed():
    listed = "\n".join(_table_after("| file | what |"))
    shipped = sorted(p.relative_to(ROOT / "problems").as_posix()
                     for p in (ROOT / "problems").rglob("*.toml"))
    assert shipped
    missing = [name for name in shipped if f"`{name}`" not in listed]
    assert missing == []


def _quick_start_commands():
    block = re.search(r"in the activated environment:\n\n```sh\n(.*?)```", README, re.S).group(1)
    return [line.split() for line in block.splitlines() if line.startswith("railtune ")]


def test_gitignore_holds_the_environment_and_what_the_quick_start_writes():
    ignored = (ROOT / ".gitignore").read_text().splitlines()
    assert ".venv/" in ignored
    outputs = [argv[i + 1] for argv in _quick_start_commands() for i, a in enumerate(argv)
               if a in ("--out", "--plot")]
    assert outputs == ["receptance.png", "tuned.json", "tuned.png"]
    assert [o for o in outputs if f"/{o}" not in ignored and o not in ignored] == []


def test_a_plain_user_install_beside_the_developer_one():
    assert "&& pip install .\n```" in README
    assert 'pip install -e ".[test]"' in README
    assert 'pip install -e ".[test]"' in (ROOT / ".ci" / "run").read_text()


def test_help_agrees_with_the_readme(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    top = " ".join(capsys.readouterr().out.split())
    for model in DAMPER_MODELS:  # every damper model, named as the guide's model table does
        assert model in top and f'| `"{model}"` |' in GUIDE
    with pytest.raises(SystemExit):
        main(["receptance", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "{wave,dense}" in text and "'wave' (default)" in text and "O(log N)" in text
    assert "[--method wave\\|dense]" in GUIDE and "`--method wave` (default)" in GUIDE
    assert "O(log N) per frequency" in README
    with pytest.raises(SystemExit):
        main(["batch", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
        "optional-dependencies"]
    assert "batch" in extras and 'pip install ".[batch]"' in text
    assert 'pip install ".[batch]"' in README


def test_the_quick_start_summary_is_the_one_printed(capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    solve = next(argv for argv in _quick_start_commands() if argv[1] == "solve")
    shown = re.search(r"prints, in the units a designer reads \(the JSON stays SI\):\n\n```\n"
                      r"(.*?)```", README, re.S).group(1)
    assert main(solve[1:solve.index("--out")]) == 0  # the same solve, no files written
    printed = capsys.readouterr().out

    def timeless(text):
        return re.sub(r"iterations, [\d.]+ s", "iterations, T s", text)

    expected = [line for line in timeless(shown).splitlines() if not line.startswith("wrote ")]
    assert timeless(printed).splitlines() == expected


def test_the_quick_start_receptance_summary_is_the_one_printed(capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    receptance = next(argv for argv in _quick_start_commands() if argv[1] == "receptance")
    shown = re.search(r"draws the figure above; it prints:\n\n```\n(.*?)```", README,
                      re.S).group(1)
    assert main(receptance[1:receptance.index("--plot")]) == 0  # no figure written
    expected = [line for line in shown.splitlines() if not line.startswith("wrote ")]
    assert capsys.readouterr().out.splitlines() == expected
