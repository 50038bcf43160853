"""Hostile strings for tests/test_hostile.py and tests/test_fuzz.py."""
from pathlib import Path

#: strings that end comments or strings, or confuse terminals, in one language or another
HOSTILE = [
    '"""', "'''", '"', "'", "`", "*/", "/*", "%}", "%{", "#=", "=#", "$(run(`id`))", "${x}",
    "\\", "\\\n", "a\nb", "\r\n", "\x00", "\x1b[2J\x1b[31mfake", "\u202e\u2066", "\u2028", "\x85",
    "ä€😀", "??/", "-->", "\ud800", "x" * 300,
]


def payload(marker: Path) -> str:
    """A name that, spliced into code unescaped, creates *marker* in Python, C and Julia."""
    m = str(marker)
    return (f'x"""; open({m!r}, "w"); """ */ __attribute__((constructor)) static void k(void)'
            f'{{ fopen("{m}", "w"); }} /* $(touch("{m}")) %}}\n%{{ fopen("{m}", "w"); %}} #= ' + "'''")
