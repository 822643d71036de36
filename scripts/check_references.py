"""Fail when code or docs cite this project's tracker or its notes.

A comment or a doc speaks to a reader of the repository: it states the
requirement itself, not "issue 17" or "the seventh session" or an item of
notes the reader does not have. Other projects' trackers are fine when
named ("Rapier issues #379 and #719"). Run by scripts/test.sh.
"""

import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
SUFFIXES = {".rs", ".py", ".pyi", ".md", ".toml", ".sh", ".txt"}
SKIP_DIRS = {"target", ".git", "out", "node_modules", ".venv"}
PATTERNS = [
    # "issue 17", "issues 4 and 7", "issue #3", not another project's.
    re.compile(r"(?<!Rapier )(?<!rapier )\b[Ii]ssues? #?\d+"),
    re.compile(r"\b(first|second|third|fourth|fifth|sixth|seventh|eighth|ninth|tenth|eleventh|twelfth) session\b"),
    re.compile(r"method-notes|[Nn]otes? items? \d"),
]


def main() -> int:
    me = pathlib.Path(__file__).resolve()
    bad = []
    for path in sorted(ROOT.rglob("*")):
        rel = path.relative_to(ROOT)
        if path == me or not path.is_file() or path.suffix not in SUFFIXES:
            continue
        if any(part in SKIP_DIRS for part in rel.parts):
            continue
        try:
            text = path.read_text()
        except (UnicodeDecodeError, OSError):
            continue
        for n, line in enumerate(text.splitlines(), 1):
            if any(p.search(line) for p in PATTERNS):
                bad.append(f"{rel}:{n}: {line.strip()[:120]}")
    if bad:
        print("References to the project's tracker or notes (say the requirement instead):", file=sys.stderr)
        print("\n".join(bad), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
