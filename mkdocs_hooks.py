"""The documentation site's hooks (``mkdocs.yml``: ``hooks`` and the mkdocstrings ``extensions``).

krondyn's docstrings are numpydoc with a few reStructuredText constructs that Markdown does
not know. :class:`KrondynDocstrings` (a griffe extension, so the docstrings stay readable in
``help()``) turns them into what mkdocstrings renders:

* the roles ``:func:`` ``:class:`` ``:meth:`` ``:attr:`` ``:mod:`` ``:data:`` ``:exc:`` ``:obj:``
  → cross-references ``<autoref identifier="full.path">`` that link to the API page of their
  target (relative targets are resolved from the docstring's own module and class; ``~`` shows
  the last name only); ``:math:`x``` → ``\\(x\\)``;
* ``.. math::`` directives → display math blocks (``$$ ... $$``, pymdownx.arithmatex);
* simple tables (``====  ====`` borders) → Markdown tables.

A role naming nothing that exists, or one of another kind, is a warning, which ``mkdocs build
--strict`` (``./run.sh docs``) turns into a failure; so is a page whose HTML still shows a
role or ``$$`` outside the rendered math. :func:`on_post_build` copies MathJax (served from the
site itself: the site works offline) from ``KRONDYN_MATHJAX`` (a MathJax 2 folder) or Debian's
``libjs-mathjax`` (``/usr/share/javascript/mathjax``; ``./run.sh docs`` installs it where it can).
"""
from __future__ import annotations

import importlib
import inspect
import logging
import os
import re
import shutil
from pathlib import Path

log = logging.getLogger("mkdocs.plugins.krondyn")

#: the roles converted to cross-references
REF_ROLES = ("func", "class", "meth", "attr", "mod", "data", "exc", "obj")
ROLE = re.compile(r":(?:py:)?(?P<role>[a-z]+):`(?P<body>[^`]+)`")
#: what a role left in a rendered page looks like (``:func:<code>x</code>`` or ``:func:`x```)
RAW_ROLE_HTML = re.compile(r":(?:py:)?(?:%s|math):(?:`|<code>)" % "|".join(REF_ROLES))


# ---------------------------------------------------------------------------
# resolving a role's target

def _import_attr(path: str):
    """The object at dotted *path* (a module, then attributes), or raise LookupError."""
    parts = path.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        except Exception:  # pragma: no cover - a module that fails to import
            continue
        for name in parts[k:]:
            if hasattr(obj, name):
                obj = getattr(obj, name)
            elif inspect.isclass(obj) and _instance_attribute(obj, name):
                obj = None      # an attribute set on instances: it exists, nothing below it
            else:
                raise LookupError(path)
        return obj
    raise LookupError(path)


def _instance_attribute(cls, name: str) -> bool:
    """Whether instances of *cls* have an attribute *name* that the class itself lacks
    (dataclass fields, annotations, ``__slots__``, ``self.NAME =`` in ``__init__``)."""
    for klass in inspect.getmro(cls):
        if name in getattr(klass, "__dataclass_fields__", {}) or name in getattr(klass, "__annotations__", {}):
            return True
        if name in (getattr(klass, "__slots__", ()) or ()):
            return True
        init = klass.__dict__.get("__init__")
        if init is not None:
            try:
                if re.search(rf"\bself\.{re.escape(name)}\s*[:=]", inspect.getsource(init)) or \
                        re.search(rf"setattr\(self, ['\"]{re.escape(name)}['\"]", inspect.getsource(init)):
                    return True
            except (OSError, TypeError):
                pass
    return False


def resolve(target: str, scope: str) -> str | None:
    """The full dotted path of *target* as written in a docstring of the object at *scope*
    (``krondyn.codegen.numeric_model.NumericModel.fk``): absolute, else from the innermost
    enclosing class or module outwards; None if nothing of that name exists."""
    target = target.strip().lstrip(".")
    candidates = []
    parts = scope.split(".") if scope else []
    for k in range(len(parts), 0, -1):
        candidates.append(".".join(parts[:k]) + "." + target)
    candidates.insert(0, target) if target.startswith("krondyn") else candidates.append(target)
    candidates.append("builtins." + target)          # float, OSError: shown as code (no link offline)
    for path in candidates:
        try:
            _import_attr(path)
        except LookupError:
            continue
        return path
    return None


def _autoref(path: str, shown: str) -> str:
    return f'<autoref identifier="{path}" optional><code>{shown}</code></autoref>'


def convert_roles(text: str, scope: str = "") -> tuple[str, list[str]]:
    """*text* with its Sphinx roles converted (see the module docstring); also the problems found
    (unknown roles, targets that do not exist)."""
    problems: list[str] = []

    def sub(m):
        role, body = m["role"], m["body"]
        if role == "math":
            return f"\\({body}\\)"
        if role not in REF_ROLES:
            problems.append(f"unknown role :{role}: in {m.group(0)!r}")
            return f"`{body}`"
        title = None
        explicit = re.fullmatch(r"(?s)(.*?)\s*<([^<>]+)>", body)
        if explicit:
            title, body = explicit.group(1), explicit.group(2)
        short = body.startswith("~")
        target = body.lstrip("~")
        path = resolve(target, scope)
        shown = title or (target.rsplit(".", 1)[-1] if short else target)
        if path is None:
            problems.append(f"{m.group(0)}: no object {target!r} (looked from {scope or 'the top level'})")
            return f"`{shown}`"
        return _autoref(path, shown)

    return ROLE.sub(sub, text), problems


# ---------------------------------------------------------------------------
# directives and tables

def convert_math_directives(text: str) -> str:
    """``.. math:: X`` (and an indented block after it) → a ``$$`` block with blank lines around."""
    lines = text.split("\n")
    out, k = [], 0
    while k < len(lines):
        m = re.match(r"^(\s*)\.\. math::\s*(.*)$", lines[k])
        if not m:
            out.append(lines[k])
            k += 1
            continue
        indent, body = m.group(1), [m.group(2)] if m.group(2).strip() else []
        k += 1
        while k < len(lines) and (not lines[k].strip() or len(lines[k]) - len(lines[k].lstrip()) > len(indent)):
            if lines[k].strip():
                body.append(lines[k].strip())
            elif body and k + 1 < len(lines) and len(lines[k + 1]) - len(lines[k + 1].lstrip()) <= len(indent):
                break
            k += 1
        out += ["", f"{indent}$$", *(indent + b for b in body), f"{indent}$$", ""]
    return "\n".join(out)


_BORDER = re.compile(r"^(\s*)(=+)(\s+=+)+\s*$")


def convert_simple_tables(text: str) -> str:
    """reStructuredText simple tables (``=====  =====`` borders) → Markdown tables (a header row
    when the table has one, else an empty one)."""
    lines = text.split("\n")
    out, k = [], 0
    while k < len(lines):
        m = _BORDER.match(lines[k])
        if not m:
            out.append(lines[k])
            k += 1
            continue
        border = lines[k]
        spans = [(s.start(), s.end()) for s in re.finditer(r"=+", border)]
        rows, borders, j = [], 1, k + 1
        while j < len(lines):
            if _BORDER.match(lines[j]):
                borders += 1
                if borders == 2 and j + 1 < len(lines) and lines[j + 1].strip() and not _BORDER.match(lines[j + 1]):
                    rows.append(None)          # the header separator
                    j += 1
                    continue
                break
            rows.append(lines[j])
            j += 1
        if j >= len(lines):                     # no closing border: not a table
            out.append(lines[k])
            k += 1
            continue

        def cells(line):
            got = []
            for c, (a, b) in enumerate(spans):
                end = spans[c + 1][0] if c + 1 < len(spans) else None
                got.append(line[a:end].strip().replace("|", "\\|"))
            return got
        indent = m.group(1)
        body = [r for r in rows if r is not None and r.strip()]
        if None in rows:
            head = cells(rows[0])
            body = [r for r in rows[rows.index(None) + 1:] if r is not None and r.strip()]
        else:
            head = [""] * len(spans)
        table = [indent + "| " + " | ".join(head) + " |", indent + "|" + "---|" * len(spans)]
        table += [indent + "| " + " | ".join(cells(r)) + " |" for r in body]
        out += ["", *table, ""]
        k = j + 1
    return "\n".join(out)


def convert_docstring(text: str, scope: str = "") -> tuple[str, list[str]]:
    """Everything above, in order: tables, math directives, roles."""
    text = convert_math_directives(convert_simple_tables(text))
    return convert_roles(text, scope)


# ---------------------------------------------------------------------------
# the griffe extension (mkdocstrings: handlers.python.options.extensions)

try:
    import griffe
except ImportError:  # the tests import this module without the docs extra
    griffe = None

if griffe is not None:
    class KrondynDocstrings(griffe.Extension):
        """Convert the reStructuredText parts of every docstring before it is parsed."""

        def on_instance(self, *, obj, **kwargs) -> None:
            if obj.docstring is None or getattr(obj, "is_alias", False):
                return
            # a class or module: its own members first; a function or attribute: its class or module's
            scope = obj.path if obj.is_class or obj.is_module else obj.parent.path if obj.parent else ""
            text, problems = convert_docstring(obj.docstring.value, scope)
            obj.docstring.value = text
            for p in problems:
                log.warning(f"{obj.path}: docstring: {p}")


# ---------------------------------------------------------------------------
# mkdocs hooks

_CODE = re.compile(r"(?s)<pre.*?</pre>|<code.*?</code>|<(div|span) class=\"arithmatex\">.*?</\1>|<script.*?</script>")


def on_post_page(output: str, page, config) -> str:
    """Fail the strict build on a page that still shows a Sphinx role or ``$$`` outside math."""
    visible = _CODE.sub("", output)
    for m in RAW_ROLE_HTML.finditer(output):
        log.warning(f"{page.file.src_path}: a Sphinx role is shown as text: {output[m.start():m.start() + 60]!r}")
        break
    if "$$" in visible:
        k = visible.index("$$")
        log.warning(f"{page.file.src_path}: unrendered math: {visible[max(0, k - 30):k + 40]!r}")
    return output


#: the MathJax 2 files the site needs (TeX input, CommonHTML or HTML-CSS output, the TeX fonts)
_MATHJAX_PARTS = ("MathJax.js", "extensions", "jax/input/TeX", "jax/output/CommonHTML", "jax/output/HTML-CSS",
                  "jax/element", "fonts/HTML-CSS/TeX/woff", "localization/en")

#: js/mathjax-config.js: MathJax 2 for pymdownx.arithmatex's generic output (\( \) in
#: span.arithmatex, \[ \] in div.arithmatex); OUTPUT is CommonHTML where the installation has it
_MATHJAX_CONFIG = """// written by mkdocs_hooks.py: MathJax 2, served from js/mathjax (the site works offline)
window.MathJax = {
  jax: ["input/TeX", "output/OUTPUT"],
  extensions: ["tex2jax.js"],
  TeX: {extensions: ["AMSmath.js", "AMSsymbols.js", "noErrors.js", "noUndefined.js"]},
  tex2jax: {inlineMath: [["\\\\(", "\\\\)"]], displayMath: [["\\\\[", "\\\\]"]], processEscapes: false,
            processEnvironments: true, ignoreClass: ".*", processClass: "arithmatex"},
  "OUTPUT": {linebreaks: {automatic: true}},
  showMathMenu: false,
  messageStyle: "none"
};
"""


def mathjax_source() -> Path | None:
    """The first MathJax 2 installation found (see the module docstring), or None."""
    candidates = []
    if os.environ.get("KRONDYN_MATHJAX"):
        candidates.append(Path(os.environ["KRONDYN_MATHJAX"]))
    candidates.append(Path("/usr/share/javascript/mathjax"))
    for c in candidates:
        if (c / "MathJax.js").is_file() and (c / "jax" / "input" / "TeX").is_dir() and \
                any((c / "jax" / "output" / o).is_dir() for o in ("CommonHTML", "HTML-CSS")):
            return c
    return None


def on_post_build(config) -> None:
    """Copy MathJax into ``site/js/mathjax`` (the pages load it from there)."""
    source = mathjax_source()
    if source is None:
        log.error("MathJax 2 not found: apt-get install libjs-mathjax (./run.sh docs does where it can), or set "
                  "KRONDYN_MATHJAX to a MathJax 2 folder")
        return
    dest = Path(config["site_dir"]) / "js" / "mathjax"
    output = "CommonHTML" if (source / "jax" / "output" / "CommonHTML").is_dir() else "HTML-CSS"
    dest.mkdir(parents=True, exist_ok=True)
    (dest.parent / "mathjax-config.js").write_text(_MATHJAX_CONFIG.replace("OUTPUT", output), encoding="utf-8")
    for part in _MATHJAX_PARTS:
        src = source / part
        if src.is_dir():
            shutil.copytree(src, dest / part, dirs_exist_ok=True)
        elif src.is_file():
            (dest / part).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / part)
