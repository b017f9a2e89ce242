"""The README is a first page that points into the docs; the guide's Python examples run."""

import os
import re

from conftest import ROOT

README = (ROOT / "README.md").read_text()
GUIDE = ROOT / "docs" / "guide.md"


def test_the_readme_is_a_first_page():
    # what railtune does, install, quick start, problem files, tests, docs: the rest is in docs/
    assert len(README.splitlines()) <= 250
    headings = re.findall(r"^## (.+)$", README, flags=re.MULTILINE)
    assert headings == ["Install", "Quick start", "Commands", "Problem files", "Tests",
                        "Documentation"]


def test_every_local_link_and_image_of_the_readme_exists():
    targets = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", README)
    local = [t for t in targets if not re.match(r"[a-z]+://", t)]
    assert "docs/images/receptance.png" in local and "docs/extending.md" in local
    assert [t for t in local if not (ROOT / t).exists()] == []


def test_the_readme_links_every_written_docs_page():
    pages = sorted(p.name for p in (ROOT / "docs").glob("*.md"))
    linked = set(re.findall(r"\]\(docs/([\w-]+\.md)", README))
    assert [p for p in pages if p not in linked and p != "index.md"] == []


def test_guide_python_blocks_run(monkeypatch, tmp_path):
    text = GUIDE.read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) >= 2
    monkeypatch.chdir(ROOT)
    namespace: dict = {}
    for block in blocks:
        # every output into tmp_path: a test never writes into the repository
        block = re.sub(r'to_csv\("([^"]+)"\)',
                       lambda m: f"to_csv({str(tmp_path / m.group(1))!r})", block)
        exec(compile(block, str(GUIDE), "exec"), namespace)
    assert namespace["result"].values.shape == (1951, 1)
    assert namespace["field"].values.shape == (400, 61)
    assert namespace["tuned"].at_bound == {"k1": "upper"}
    assert os.path.exists(tmp_path / "r.csv") and os.path.exists(tmp_path / "noise.csv")
