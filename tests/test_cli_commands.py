"""The command line: one module per command returning a result; errors in the file's words."""

import argparse
import importlib
import os

import pytest

from railtune.cli import main
from railtune.cli.main import COMMANDS
from railtune.cli.parser import build_parser
from railtune.cli.result import EXIT_NOT_SOLVED, CommandResult
from railtune.core.errors import RailtuneError

os.environ.setdefault("MPLBACKEND", "Agg")


def test_every_command_of_the_parser_has_a_module_with_run():
    parser = build_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    assert set(sub.choices) == set(COMMANDS)
    for name in COMMANDS:
        assert callable(importlib.import_module(COMMANDS.lookup(name)).run)
    with pytest.raises(RailtuneError, match=r"did you mean|known|registered"):
        COMMANDS.lookup("recepance")


@pytest.mark.parametrize("command", ["receptance", "decay-rate", "bloch"])
def test_a_command_returns_its_result_and_leaves_the_arguments_alone(problems_dir, tmp_path,
                                                                     command):
    path = str(problems_dir / "paper-d595-damped.toml")
    if command == "decay-rate":
        path = str(problems_dir / "paper-d595-decay-rate.toml")
    args = build_parser().parse_args([command, path, "--out", str(tmp_path / "t.csv")])
    before = dict(vars(args))
    result = importlib.import_module(COMMANDS.lookup(command)).run(args)
    assert isinstance(result, CommandResult) and result.exit_status == 0
    assert vars(args) == before  # nothing handed back through the Namespace
    assert [o.path for o in result.outputs] == [str(tmp_path / "t.csv")]
    assert not (tmp_path / "t.csv").exists()  # main writes the files, the command does not


def test_a_domain_error_with_a_field_names_the_file_key_and_value(problems_dir, monkeypatch,
                                                                  capsys):
    import railtune.analysis.compute as compute

    def refuse(*args, **kwargs):
        raise RailtuneError("too few sleepers for the EN 15461 positions; give at least 140",
                            field="support.sleepers", value=60)

    monkeypatch.setattr(compute, "decay_rate", refuse)
    path = str(problems_dir / "paper-d595-decay-rate.toml")
    assert main(["decay-rate", path]) == 2
    err = capsys.readouterr().err
    assert err == (f"railtune: error: {path}: [support] sleepers = 60: too few sleepers for "
                   f"the EN 15461 positions; give at least 140\n")


def test_main_prints_the_lines_writes_the_outputs_and_returns_the_status(monkeypatch, tmp_path,
                                                                         capsys):
    from railtune.cli import receptance
    from railtune.cli.result import Output

    target = tmp_path / "x.txt"

    def run(args):
        return CommandResult(("a line",), (Output(str(target), lambda p: target.write_text("x")),),
                             ("did not converge",), EXIT_NOT_SOLVED)

    monkeypatch.setattr(receptance, "run", run)
    assert main(["receptance", "anything.toml"]) == EXIT_NOT_SOLVED
    out, err = capsys.readouterr()
    assert out == f"a line\nwrote {target}\n" and target.read_text() == "x"
    assert err == "railtune: warning: did not converge\n"


def test_the_warnings_given_before_an_error_are_printed_with_it(problems_dir, monkeypatch,
                                                                capsys):
    import railtune.analysis.compute as compute
    import railtune.problemfile.plausibility as plausibility

    def refuse(*args, **kwargs):
        raise RailtuneError("cannot compute this track")

    monkeypatch.setattr(plausibility, "warning_lines", lambda problem: ["k1 looks like kN/m"])
    monkeypatch.setattr(compute, "decay_rate", refuse)
    assert main(["decay-rate", str(problems_dir / "paper-d595-decay-rate.toml")]) == 2
    assert capsys.readouterr().err == ("railtune: warning: k1 looks like kN/m\n"
                                       "railtune: error: cannot compute this track\n")
