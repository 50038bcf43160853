"""The documentation: every page is in the site's navigation, the quick start's Python runs
as written, and no page names a file outside the repository. (The site itself is built with
warnings as errors by ``./run.sh docs`` in CI, .ci/run.)"""
import re
import subprocess
import sys
from pathlib import Path

import pytest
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


# ---------------------------------------------------------------------------
# the site renders the docstrings' reStructuredText: roles, math, simple tables (mkdocs_hooks.py)

import ast  # noqa: E402

sys.path.insert(0, str(ROOT))
import mkdocs_hooks  # noqa: E402


def _docstrings():
    """(scope, docstring) of every module, class and function of the package, from the source."""
    for path in sorted((ROOT / "krondyn").rglob("*.py")):
        module = ".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
        tree = ast.parse(path.read_text(encoding="utf-8"))

        def walk(node, scope):
            doc = ast.get_docstring(node, clean=True)
            if doc:
                yield scope, doc
            for child in ast.iter_child_nodes(node):
                if isinstance(child, (ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
                    inner = f"{scope}.{child.name}"
                    # a function's references are looked up from its class or module (as the site does)
                    yield from walk(child, inner if isinstance(child, ast.ClassDef) else scope)
        yield from walk(tree, module)


def test_every_sphinx_role_in_the_docstrings_is_one_the_site_renders():
    roles, problems = 0, []
    for scope, doc in _docstrings():
        roles += len(mkdocs_hooks.ROLE.findall(doc))
        text, found = mkdocs_hooks.convert_docstring(doc, scope)
        problems += [f"{scope}: {p}" for p in found]
        assert not mkdocs_hooks.ROLE.search(text), (scope, mkdocs_hooks.ROLE.search(text).group(0))
    assert roles > 100                           # the package does use them (func, class, meth, attr, mod, ...)
    assert not problems, "\n".join(problems)


def test_roles_become_cross_references_and_math():
    text, problems = mkdocs_hooks.convert_docstring(
        "See :func:`krondyn.compile`, :class:`~krondyn.robot.Robot`, :meth:`fk`, :mod:`krondyn.io.urdf`, "
        ":func:`the loader <krondyn.io.loader.load>` and :math:`R I R^T`.", "krondyn.codegen.numeric_model.NumericModel")
    assert problems == []
    assert '<autoref identifier="krondyn.compile" optional><code>krondyn.compile</code></autoref>' in text
    assert '<autoref identifier="krondyn.robot.Robot" optional><code>Robot</code></autoref>' in text
    assert 'identifier="krondyn.codegen.numeric_model.NumericModel.fk"' in text
    assert '<code>the loader</code>' in text and 'identifier="krondyn.io.loader.load"' in text
    assert r"\(R I R^T\)" in text
    _, problems = mkdocs_hooks.convert_docstring("a :func:`no_such_function` and :foo:`bar`", "krondyn.robot")
    assert len(problems) == 2 and "no object 'no_such_function'" in problems[0] and ":foo:" in problems[1]


def test_simple_tables_and_math_directives_become_markdown():
    doc = ("Methods:\n\n========  ===============\n``M(q)``  (n, n): eq. (28)\n``g(q)``  (n,): eq. (45)\n"
           "========  ===============\n\n"
           "and\n\n.. math:: C = U - V^T/2\n\nend")
    text = mkdocs_hooks.convert_docstring(doc)[0]
    assert "| `` | `` |" not in text
    rows = [ln for ln in text.splitlines() if ln.startswith("|")]
    assert rows[1] == "|---|---|" and len(rows) == 4
    assert rows[2].startswith("| ``M(q)``") and "eq. (28)" in rows[2]
    assert "\n\n$$\nC = U - V^T/2\n$$\n\n" in text


def test_the_page_check_catches_raw_roles_and_unrendered_math(caplog):
    class Page:
        class file:
            src_path = "x.md"
    with caplog.at_level("WARNING", logger="mkdocs.plugins.krondyn"):
        mkdocs_hooks.on_post_page("<p>see :func:<code>krondyn.load</code></p>", Page, {})
        mkdocs_hooks.on_post_page("<p>$$ M_{11} = 1 $$ $$ M_{12} = 0 $$</p>", Page, {})
        mkdocs_hooks.on_post_page('<div class="arithmatex">\\[ M_{11} \\]</div><code>$$</code>', Page, {})
    messages = [r.getMessage() for r in caplog.records]
    assert len(messages) == 2 and "Sphinx role" in messages[0] and "unrendered math" in messages[1]


def test_the_paper_report_separates_its_display_blocks():
    import sympy as sp

    from krondyn.experiments.paper import _latex_entries
    lines = _latex_entries("g", sp.Matrix([[sp.Symbol("a")], [0], [1]]))
    assert lines == ["$$ g_{1} = a $$", "", "$$ g_{2} = 0 $$", "", "$$ g_{3} = 1 $$"]
    report = (DOCS / "paper" / "report.md").read_text(encoding="utf-8").splitlines()
    for k, line in enumerate(report):
        if line.startswith("$$"):
            assert report[k - 1] == "" and report[k + 1] == "", k


@pytest.mark.slow
def test_the_site_builds_with_links_tables_and_math(tmp_path):
    """The whole site, --strict (CI builds it again with ./run.sh docs, which installs the docs extra
    and MathJax; the test environment has them only where the docs extra is installed)."""
    pytest.importorskip("mkdocs", reason="the docs extra (./run.sh docs builds the site in CI)")
    pytest.importorskip("mkdocstrings")
    res = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
                         cwd=ROOT, capture_output=True, text=True, timeout=600,
                         env={**__import__("os").environ, "PYTHONPATH": str(ROOT)})
    assert res.returncode == 0, res.stderr[-3000:]
    site = tmp_path / "site"
    pages = {p: p.read_text(encoding="utf-8") for p in site.rglob("*.html")}
    for p, html in pages.items():
        assert not mkdocs_hooks.RAW_ROLE_HTML.search(html), p
    api = pages[site / "api" / "codegen" / "index.html"]
    assert "<td><code>M(q)</code></td>" in api                            # NumericModel's method table
    links = re.findall(r'<a class="autorefs autorefs-internal"[^>]*href="([^"]+)"', "".join(pages.values()))
    assert len(links) > 100
    report = pages[site / "paper" / "report" / "index.html"]
    assert report.count('<div class="arithmatex">\\[') == 18              # 6 of M, 9 of C, 3 of g, one each
    assert "js/mathjax/MathJax.js" in report and (site / "js" / "mathjax" / "MathJax.js").is_file()
