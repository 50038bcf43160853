"""Text from input files (robot names, file names, user titles) for each renderer, escaped
in one place per renderer so that no caller splices raw text:

* the terminal: :func:`krondyn.errors.printable` (control characters shown as escapes);
* matplotlib: :func:`plot_text` — a ``$`` would start mathtext, whose parser raises on
  ``$\\undefinedmacro$`` or recurses on 200 nested braces, and 200 000 characters take half a
  minute to lay out;
* Markdown (report.md): :func:`markdown_text` for running text and :func:`markdown_code` for a
  code span — a name must not add headings, links, images or raw HTML to a report.

>>> plot_text("$\\\\undefinedmacro$ arm")
'\\\\$\\\\undefinedmacro\\\\$ arm'
>>> markdown_text("<img src=x onerror=alert(1)> *arm*")
'&lt;img src=x onerror=alert\\\\(1\\\\)&gt; \\\\*arm\\\\*'
>>> markdown_code("a`b")
'`` a`b ``'
"""
from __future__ import annotations

from .errors import printable

__all__ = ["plot_text", "markdown_text", "markdown_code", "PLOT_TEXT_LIMIT", "MARKDOWN_TEXT_LIMIT"]

#: most characters of file text shown in a plot (titles, labels); longer text is cut with "..."
PLOT_TEXT_LIMIT = 200
#: most characters of file text in a report
MARKDOWN_TEXT_LIMIT = 2000

#: characters that can start or end Markdown markup anywhere in a line (emphasis, code, links,
#: images, tables, strikethrough, math), escaped with a backslash ...
_MARKDOWN_PUNCTUATION = set("\\`*_{}[]()!|~$.#")     # "." for "1." (a list), "#" ends a heading
#: ... and those that do only at the start of a line (headings, lists, quotes, rules)
_MARKDOWN_LINE_START = set("+-=")            # (">" becomes &gt;, which quotes nothing)


def plot_text(text, limit: int = PLOT_TEXT_LIMIT) -> str:
    """*text* as matplotlib shows it literally: control characters escaped, at most *limit*
    characters, every ``$`` escaped (no mathtext).

    Parameters
    ----------
    text : str
        A robot's name, a file name, a user's ``--title``.
    limit : int
        Longest result before ``$`` escaping.

    Returns
    -------
    str
        Text for ``set_title``, ``set_xlabel``, ``legend`` labels, ``fig.text``.
    """
    return printable(text, limit=limit).replace("$", r"\$")


def markdown_text(text, limit: int = MARKDOWN_TEXT_LIMIT) -> str:
    """*text* as literal Markdown running text: control characters escaped, at most *limit*
    characters, ``& < >`` as HTML entities (no raw HTML), every character that can start or end
    markup backslash-escaped (no emphasis, links, images, tables or code), and the first one
    too if it could start a heading or a list."""
    out = []
    body = printable(text, limit=limit)
    if body[:1] in _MARKDOWN_LINE_START:
        out.append("\\")                # "#", "-" would start a heading or a list
    for ch in body:
        if ch == "&":
            out.append("&amp;")
        elif ch == "<":
            out.append("&lt;")
        elif ch == ">":
            out.append("&gt;")
        elif ch in _MARKDOWN_PUNCTUATION:
            out.append("\\" + ch)
        else:
            out.append(ch)
    return "".join(out)


def markdown_code(text, limit: int = MARKDOWN_TEXT_LIMIT) -> str:
    """*text* as a Markdown code span: control characters escaped, at most *limit* characters,
    fenced by one more backtick than its longest run of backticks (so it cannot end the span;
    inside a code span nothing else is markup)."""
    body = printable(text, limit=limit)
    longest = run = 0
    for ch in body:
        run = run + 1 if ch == "`" else 0
        longest = max(longest, run)
    fence = "`" * (longest + 1)
    pad = " " if longest or body.startswith("`") or body.endswith("`") else ""
    return f"{fence}{pad}{body}{pad}{fence}"
