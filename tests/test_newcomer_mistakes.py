"""The newcomer's mistakes (``benchmarks/bench_newcomer_mistakes.py``): the quick ones, each right.

The full list (some 90 mistakes, minutes) is the benchmark's; here the fast ones run, each in
a fresh process, and the classifier is checked against outcomes made by hand.
"""

import subprocess
import sys
from pathlib import Path

from benchmarks import bench_newcomer_mistakes as nm

ROOT = Path(__file__).resolve().parent.parent


def test_the_quick_mistakes_are_each_handled_as_they_should_be():
    proc = subprocess.run([sys.executable, "-m", "benchmarks.bench_newcomer_mistakes", "--quick"],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    first = proc.stdout.splitlines()[0]
    quick = sum(m.quick for m in nm.MISTAKES)
    assert first.startswith(f"{quick} mistakes: {quick} handled as they should be")


def test_every_mistake_has_a_unique_name_and_right_outcomes():
    names = [m.name for m in nm.MISTAKES]
    assert len(names) == len(set(names)) and len(names) >= 70
    for mistake in nm.MISTAKES:
        assert set(mistake.right) <= set(nm.GOOD), mistake.name
        assert (mistake.python is None) or mistake.argv == nm.Mistake("x", "y").argv


def _outcome(tmp_path, status, err="", out="", **mistake):
    return nm._classify(nm.Mistake("m", "what", **mistake), tmp_path, status, out, err)


def test_the_classifier_tells_the_outcomes_apart(tmp_path):
    one = "railtune: error: paper-d595-damped.toml: [support] pad_stifness = 1: unknown key"
    assert _outcome(tmp_path, 2, one) == "refused"
    assert _outcome(tmp_path, 2, "railtune: error: unknown key") == "vague"  # names no file
    assert _outcome(tmp_path, 2, one + "\nand a second line") == "vague"
    assert _outcome(tmp_path, 1, "Traceback (most recent call last):\n  ...") == "traceback"
    assert _outcome(tmp_path, -9) == "traceback"  # killed, as out of memory
    assert _outcome(tmp_path, 0, "railtune: warning: k1 = 120 ...") == "warned"
    assert _outcome(tmp_path, 0, out="ranges analysed --at start", said="ranges") == "said"
    assert _outcome(tmp_path, 0, out="x = 59 m: max ...") == "silent"
    assert _outcome(tmp_path, 0, right=("ok",)) == "ok"
    interrupt = {"interrupt": (2, 1.0), "outputs": ("t.json",)}
    assert _outcome(tmp_path, 130, "railtune: interrupted", **interrupt) == "interrupted"
    assert _outcome(tmp_path, 1, "railtune: warning: did not converge", **interrupt) == "wrong"
    (tmp_path / "t.json").write_text("{}")
    assert _outcome(tmp_path, 130, "railtune: interrupted", **interrupt) == "wrong"  # left
    assert _outcome(tmp_path, 2, one, outputs=("t.json",)) == "wrong"
    assert _outcome(tmp_path, 0, "\n[left running: 2 process(es) of the command, killed]") \
        == "wrong"
