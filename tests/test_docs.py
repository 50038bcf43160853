"""The documentation: every page is in the site's navigation, the quick start's Python runs
as written, and no page names a file outside the repository. (The site itself is built with
warnings as errors by ``./run.sh docs`` in CI, .ci/run.)"""
import re
import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _nav_files(node):
    if isinstance(node, str):
        yield node
    elif isinstance(node, list):
        for item in node:
            yield from _nav_files(item)
    elif isinstance(node, dict):
        for value in node.values():
            yield from _nav_files(value)


def test_every_page_is_in_the_navigation():
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))
    assert config["docs_dir"] == "docs" and config["site_dir"] == "site" and config["strict"] is True
    nav = set(_nav_files(config["nav"]))
    pages = {str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md")}
    assert pages == nav, (sorted(pages - nav), sorted(nav - pages))
    handler = config["plugins"][1]["mkdocstrings"]["handlers"]["python"]["options"]
    assert handler["docstring_style"] == "numpy"


def test_quickstart_python_runs_as_written(tmp_path):
    text = (DOCS / "quickstart.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert len(blocks) >= 6
    script = tmp_path / "quickstart.py"
    script.write_text("\n".join(blocks), encoding="utf-8")
    res = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, cwd=tmp_path,
                         env={"PYTHONPATH": str(ROOT), "KRONDYN_CACHE_DIR": str(tmp_path / "cache"),
                              "PATH": "/usr/bin:/bin"}, timeout=600)
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    # each print's expected value is the comment beside it in the page
    expected = [c.strip() for b in blocks for c in re.findall(r"print\(.*\)\s+#\s*(.*)", b)]
    assert len(lines) == len(expected)
    for got, want in zip(lines, expected):
        head = want.split(":")[0].split(" (")[0].strip()
        if head.startswith("the number"):
            assert got.isdigit()
        else:
            assert got == head, (got, want)


OUTSIDE = re.compile(r"(?<![\w.])/(?:work|tmp|home|root|opt|Users)/[\w./-]*")


def test_docs_name_no_file_outside_the_repository():
    files = list(DOCS.rglob("*.md")) + [ROOT / "README.md", ROOT / "benchmarks" / "notes.md"]
    for f in files:
        hits = OUTSIDE.findall(f.read_text(encoding="utf-8"))
        assert not hits, (f.relative_to(ROOT), hits)
