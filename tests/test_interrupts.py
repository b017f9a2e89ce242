"""Interrupts that always mean the same: Ctrl-C and SIGTERM, wherever they fall.

A command interrupted anywhere (loading, the relaxation, IPOPT, a fit, writing)
prints one line, exits 130 (Ctrl-C) or 143 (SIGTERM) and leaves no file: no output,
no temporary file.  The command-line tests run ``railtune`` in a subprocess that
sends itself the signal at a chosen point (``interrupting.py``), so it lands there
however loaded the machine.  A batch given SIGTERM ends its workers, keeps what is
finished, writes its summary and resumes.
"""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

HERE = Path(__file__).resolve().parent

EXIT = {"SIGINT": (130, "railtune: interrupted\n"), "SIGTERM": (143, "railtune: terminated\n")}


def _interrupted(folder, point, n, name, *args):
    """Run ``railtune args`` in ``folder``, sending ``name`` at the ``n``-th ``point``."""
    env = {**os.environ, "MPLBACKEND": "Agg",
           "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    # a shell running us in the background hands its children SIGINT ignored: give the
    # command the default disposition, as a terminal would
    return subprocess.run([sys.executable, str(HERE / "interrupting.py"), point, str(n), name,
                           *map(str, args)],
                          cwd=folder, env=env, capture_output=True, text=True, timeout=300,
                          preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def _only(folder, *names):
    """Assert that ``folder`` holds ``names`` and nothing else (no output, no temporary)."""
    assert sorted(p.name for p in Path(folder).iterdir()) == sorted(names)


def _tuning(problems_dir, folder):
    text = (problems_dir / "tuning" / "tune-d595-band-average.toml").read_text()
    text = text.replace("sleepers = 200", "sleepers = 30").replace("count = 381", "count = 40")
    (folder / "tune.toml").write_text(text)
    return "tune.toml"


@pytest.mark.slow
@pytest.mark.parametrize("name", EXIT)
@pytest.mark.parametrize(("point", "n"), [("ipopt", 5), ("relaxation", 1), ("load", 1),
                                          ("write", 1), ("write", 3)])
def test_an_interrupted_solve_says_one_line_and_writes_nothing(problems_dir, tmp_path, point,
                                                               n, name):
    problem = _tuning(problems_dir, tmp_path)
    proc = _interrupted(tmp_path, point, n, name, "solve", problem, "--out", "t.json",
                        "--out-problem", "tuned.toml", "--plot", "t.png")
    assert (proc.returncode, proc.stderr) == EXIT[name], proc.stdout
    assert proc.stdout == ""
    _only(tmp_path, problem)


@pytest.mark.slow
@pytest.mark.parametrize("name", EXIT)
@pytest.mark.parametrize(("point", "n"), [("ipopt", 30), ("after-ipopt", 1), ("write", 2)])
def test_an_interrupted_calibration_says_one_line_and_writes_nothing(problems_dir, tmp_path,
                                                                     point, n, name):
    for file in ("site-a.toml", "site-a-tdr.csv"):
        (tmp_path / file).write_text((problems_dir / "calibration" / file).read_text())
    proc = _interrupted(tmp_path, point, n, name, "calibrate", "site-a.toml",
                        "--out", "fitted.toml", "--json", "fit.json", "--plot", "fit.png")
    assert (proc.returncode, proc.stderr) == EXIT[name], proc.stdout
    assert proc.stdout == ""
    _only(tmp_path, "site-a.toml", "site-a-tdr.csv")


@pytest.mark.slow
@pytest.mark.parametrize("name", EXIT)
@pytest.mark.parametrize(("command", "problem", "sleepers"),
                         [("receptance", "paper-d595-damped", 30),
                          ("noise", "paper-d595-noise", 200)])  # 200: EN 15461's positions
def test_an_analysis_interrupted_while_writing_leaves_no_file(problems_dir, tmp_path, command,
                                                              problem, sleepers, name):
    text = (problems_dir / f"{problem}.toml").read_text()
    text = re.sub(r"^count = \d+", "count = 240", text, flags=re.M)
    (tmp_path / "p.toml").write_text(text.replace("sleepers = 200", f"sleepers = {sleepers}"))
    proc = _interrupted(tmp_path, "write", 2, name, command, "p.toml", "--out", "a.csv",
                        "--plot", "a.png")  # halfway through the figure, the table done
    assert (proc.returncode, proc.stderr) == EXIT[name], proc.stdout
    _only(tmp_path, "p.toml")


def test_the_python_solve_raises_keyboard_interrupt_on_ctrl_c(problems_dir, tmp_path,
                                                              monkeypatch, capfd):
    import railtune
    from railtune.derivatives.callback import ReceptanceCallback

    problem = railtune.load_problem(tmp_path / _tuning(problems_dir, tmp_path))
    evaluate, calls, done = ReceptanceCallback.eval_buffer, [], []

    def evaluating(self, arg, res):
        calls.append(1)
        if len(calls) == 5:  # inside IPOPT, which would take it for a failed start
            os.kill(os.getpid(), signal.SIGINT)
        status = evaluate(self, arg, res)
        done.append(1)
        return status

    monkeypatch.setattr(ReceptanceCallback, "eval_buffer", evaluating)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)  # whatever xdist set
    try:
        with pytest.raises(KeyboardInterrupt):
            railtune.solve(problem)
    finally:
        signal.signal(signal.SIGINT, previous)
    # the solve stopped there: no evaluation after it, no further start, no metrics (CasADi
    # 3.8.0 and 3.8.1 took the interrupt for a failed evaluation and went on calling, some
    # 1080 times, each refused; hence the floor casadi>=3.8.2)
    assert len(done) == 4 and len(calls) == 5
    assert "KeyboardInterruptException" not in capfd.readouterr().err


def test_an_interrupt_as_the_temporary_file_is_made_leaves_none(tmp_path, monkeypatch):
    from railtune.core import files

    create = files._create_temporary

    def creating(path):
        made = create(path)
        os.kill(os.getpid(), signal.SIGINT)  # before the writer has noted it for removal
        return made

    monkeypatch.setattr(files, "_create_temporary", creating)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            files.write_text_atomic(tmp_path / "out.csv", "a,b\n")
    finally:
        signal.signal(signal.SIGINT, previous)
    _only(tmp_path)


def test_noticed_turns_what_an_interrupt_became_back_into_it():
    from railtune.core.interrupts import Terminated, noticed, shielded, sigterm_interrupts

    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt), noticed() as seen:
            try:
                os.kill(os.getpid(), signal.SIGINT)
            except KeyboardInterrupt:  # what CasADi does with it
                raise RuntimeError("Error in Function::call: KeyboardInterrupt") from None
        assert seen.signals == [signal.SIGINT] and not seen.terminated
        with pytest.raises(Terminated), sigterm_interrupts(), noticed() as seen:
            try:
                os.kill(os.getpid(), signal.SIGTERM)
            except KeyboardInterrupt:  # swallowed: IPOPT's "failed start"
                pass
        assert seen.terminated
        assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
        with shielded():  # the clean-up after an interrupt: a second one is not acted on
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.01)
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, previous)


def _descendants(pid):
    """Return the PIDs of the processes under ``pid`` (Linux /proc)."""
    found, todo = [], [pid]
    while todo:
        parent = todo.pop()
        for task in Path(f"/proc/{parent}/task").glob("*"):
            try:
                children = (task / "children").read_text().split()
            except OSError:
                continue
            found += map(int, children)
            todo += map(int, children)
    return found


def _alive(pid):
    """Return True if ``pid`` runs (not a zombie: one ended, waiting to be reaped)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state != "Z"


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs Linux's /proc")
def test_sigterm_ends_the_batch_and_its_workers_keeps_the_finished_and_resumes(problems_dir,
                                                                               tmp_path):
    from test_batch import _slow_batch, _summary

    from railtune.batch import run_batch

    folder, out = tmp_path / "problems", tmp_path / "out"
    quick = _slow_batch(problems_dir, folder)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(ROOT), os.environ.get("PYTHONPATH", "")])}
    log = tmp_path / "stderr.txt"  # a file, not a pipe: orphans would hold a pipe open
    with log.open("w") as stderr:
        child = subprocess.Popen([sys.executable, "-m", "railtune", "batch", str(folder),
                                  "--out", str(out), "--workers", "2"],
                                 env=env, stdout=subprocess.DEVNULL, stderr=stderr)
    workers = []
    try:
        deadline = time.monotonic() + 120
        while not (out / "a-quick.json").exists() and time.monotonic() < deadline:
            assert child.poll() is None, log.read_text()
            time.sleep(0.05)
        while len(workers) < 2 and time.monotonic() < deadline:  # both slow runs going
            workers = _descendants(child.pid)
            time.sleep(0.05)
        assert len(workers) >= 2, workers
        child.send_signal(signal.SIGTERM)
        child.wait(timeout=120)
        deadline = time.monotonic() + 60
        while any(map(_alive, workers)) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not [pid for pid in workers if _alive(pid)], "workers left running"
    finally:
        child.kill()
        for pid in workers:  # a failed test leaves no orphan behind either
            if _alive(pid):
                os.kill(pid, signal.SIGKILL)
    err = log.read_text()
    assert child.returncode == 143, err
    last = err.splitlines()[-1]  # after the progress lines
    assert last.startswith("railtune: terminated: 1 of 3 runs finished") and "rerun" in last
    assert "Traceback" not in err
    assert sorted(p.name for p in out.iterdir()) == ["a-quick.json", "a-quick.png", "summary.csv"]
    assert json.loads((out / "a-quick.json").read_text())["status"] == "optimal"
    assert [r["run"] for r in _summary(out)] == ["a-quick"]
    for name in ("b-slow", "c-slow"):  # the rerun skips the finished run (the rest made quick)
        (folder / f"{name}.toml").write_text(quick)
    report = run_batch([folder], out, workers=2, progress=False)
    assert report.ok and report.skipped == 1 and len(report.records) == 3
    assert np.isfinite(report.records[0].result.objective.value)
