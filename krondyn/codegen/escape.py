r"""The one way text from an input file reaches generated code: one escaping
function per target language.

A robot's name, source, notes, link and parameter names come from files that
anyone can write. Generated code (the NumPy backend's module, the C
extension, every ``export`` language, and any later backend) never contains
such text except through the function of this module for its language. Each
function returns *printable ASCII* that

* cannot end the comment or string it is placed in (no quote of any kind, no
  ``*/``, no ``%}``, no ``=#``, no newline, no backslash-newline, no
  trigraph, no ``$`` interpolation);
* holds no control character, NUL or terminal escape, and no non-ASCII
  character (so the file means the same under any encoding a tool assumes,
  and bidirectional-text tricks cannot hide code);
* is, where the language has escapes, a faithful spelling: the string
  literal (or docstring) it forms evaluates back to the original text.

=========  ======================  =====================================================
language   function                safe inside
=========  ======================  =====================================================
C          :func:`c_text`          ``/* ... */``, ``// ...``, ``"..."`` (octal escapes)
Python     :func:`python_text`     every string literal and docstring, ``# ...``
Octave     :func:`octave_text`     ``% ...``, ``# ...``, ``"..."`` (octal escapes)
Julia      :func:`julia_text`      string literals and docstrings, ``# ...``
=========  ======================  =====================================================

>>> python_text("x" + 3 * '"' + "; import os")
'x\\x22\\x22\\x22; import os'
>>> c_text("a */ b")
'a \\052/ b'
>>> julia_text('costs $(run(`ls`))')
'costs \\$(run(\\x60ls\\x60))'
"""
from __future__ import annotations

__all__ = ["c_text", "python_text", "octave_text", "julia_text", "python_string", "c_string",
           "identifier"]

#: characters that pass unchanged in every language (printable ASCII without
#: quotes, backslash, and the characters that start or end comments or
#: interpolation in one of the languages)
_COMMON = frozenset(chr(c) for c in range(0x20, 0x7F)) - set("\"'\\`")


def _clean(text) -> str:
    """*text* as a str with lone surrogates replaced (they cannot be encoded)."""
    text = str(text)
    return text.encode("utf-8", "replace").decode("utf-8") if any(0xD800 <= ord(c) <= 0xDFFF for c in text) \
        else text


def _octal(text: str, safe: frozenset) -> str:
    out = []
    for ch in text:
        if ch in safe:
            out.append(ch)
        else:
            out.extend(f"\\{b:03o}" for b in ch.encode("utf-8"))
    return "".join(out)


def _hex(text: str, safe: frozenset, extra: dict | None = None) -> str:
    out = []
    for ch in text:
        if extra and ch in extra:
            out.append(extra[ch])
        elif ch in safe:
            out.append(ch)
        elif ord(ch) < 0x100:
            out.append(f"\\x{ord(ch):02x}")
        elif ord(ch) < 0x10000:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(f"\\U{ord(ch):08x}")
    return "".join(out)


_C_SAFE = _COMMON - set("*?")


def c_text(text) -> str:
    r"""*text* for a C comment or the inside of a C string literal.

    Every character but printable ASCII less ``" ' \ ` * ?`` becomes a
    three-digit octal escape of its UTF-8 bytes (bounded: ``\101`` never
    swallows a following digit as ``\x41`` would swallow hex); without ``*``
    no comment can end or nest, without ``?`` no trigraph can form.

    >>> c_text('end */ "q"\n')
    'end \\052/ \\042q\\042\\012'
    """
    return _octal(_clean(text), _C_SAFE)


def c_string(text) -> str:
    """A complete C string literal holding *text* (:func:`c_text` in double quotes)."""
    return f'"{c_text(text)}"'


def python_text(text) -> str:
    r"""*text* for the inside of any Python string literal (also a docstring) or a ``#`` comment.

    Quotes, backslash and every character that is not printable ASCII become
    ``\xhh``, ``\uhhhh`` or ``\Uhhhhhhhh`` (fixed widths), so a (non-raw)
    literal evaluates back to *text* exactly.

    >>> import ast
    >>> text = 'a' + 3 * '"' + 'b' + chr(10)
    >>> ast.literal_eval(3 * '"' + python_text(text) + 3 * '"') == text
    True
    """
    return _hex(_clean(text), _COMMON)


def python_string(text) -> str:
    """A complete Python string literal holding *text*."""
    return f'"{python_text(text)}"'


_OCTAVE_SAFE = _COMMON - set("{}")


def octave_text(text) -> str:
    r"""*text* for an Octave/MATLAB ``%`` comment (help text) or a double-quoted string.

    As :func:`c_text`, with octal escapes (Octave's double-quoted strings
    read ``\ooo``); braces are escaped too, so that no line can read
    ``%{`` or ``%}`` (block comment markers).

    >>> octave_text("%}\nx")
    '%\\175\\012x'
    """
    return _octal(_clean(text), _OCTAVE_SAFE)


def julia_text(text) -> str:
    r"""*text* for the inside of a Julia string literal or docstring (single or triple quotes).

    ``$`` is escaped (``\$``: no interpolation), and quotes, backslash and
    characters that are not printable ASCII become ``\xhh`` (ASCII) or
    ``\uhhhh`` / ``\Uhhhhhhhh`` (fixed widths), so the literal evaluates back
    to *text*. ``#=`` cannot open a comment inside a string.

    >>> julia_text('#= "x" =#')
    '#= \\x22x\\x22 =#'
    """
    return _hex(_clean(text), _COMMON - {"$"}, {"$": "\\$"})


def identifier(text, *, prefix: str = "r_") -> str:
    """An identifier-safe form of *text* (``[a-z0-9_]``, not starting with a digit), for
    file and function names.

    Octave needs a letter first and at most 63 characters in a function
    name (``<ident>_tau``): the result starts with a letter and has at most 48.

    >>> identifier("UR5e arm"), identifier("7dof"), identifier("$(x)")
    ('ur5e_arm', 'r_7dof', 'r___x_')
    """
    s = "".join(ch if ch.isascii() and (ch.isalnum() or ch == "_") else "_" for ch in _clean(text))
    if not s or not s[0].isalpha():
        s = prefix + s
    return s.lower()[:48]
