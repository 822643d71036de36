"""Fill the docstrings missing from crates/limb-py/python/limb_mpc/_core.pyi
with the extension's own (the Rust doc comments of the bindings), so that
the stub carries every docstring and each is written once, in Rust.

    pip install ./crates/limb-py && python scripts/stub_docs.py

Only items without a docstring in the stub are filled; a hand-written stub
docstring (one with an example, say) is kept. `tests/test_stubs.py` checks
that every item has one.
"""

import inspect
import pathlib
import re
import sys

import limb_mpc._core as core

STUB = pathlib.Path(__file__).resolve().parent.parent / "crates/limb-py/python/limb_mpc/_core.pyi"


def runtime_doc(cls, name):
    """The extension's docstring of `name` (a class member when `cls`)."""
    obj = getattr(core, cls) if cls else core
    target = getattr(obj, name, None) if name else obj
    doc = inspect.getdoc(target) if target is not None else None
    # A class's constructor documents itself through the class's text
    # signature (PyO3's is __new__; object's own docstring is no API's).
    if doc and name in ("__init__", "__new__"):
        return None
    return doc


def quoted(doc, indent):
    lines = doc.strip().splitlines()
    body = ("\n" + indent).join(lines)
    return f'{indent}"""{body}"""'


def main():
    lines = STUB.read_text().splitlines()
    out = []
    cls = None
    i = 0
    while i < len(lines):
        line = lines[i]
        m_cls = re.match(r"^class (\w+)[(:]", line)
        if m_cls:
            cls = m_cls.group(1)
        elif line and not line.startswith((" ", "#", "@")) and not line.startswith("class"):
            cls = None if line.startswith("def ") or "=" in line else cls
        m_def = re.match(r"^(\s*)def (\w+)\(", line)
        m_attr = re.match(r"^(\s+)(\w+): [^=]+$", line) if cls else None
        if m_def:
            indent, name = m_def.group(1), m_def.group(2)
            # The signature may span lines; it ends at the line ending in ':' or ': ...'.
            j = i
            while not re.search(r":\s*(\.\.\.)?$", lines[j]):
                j += 1
            sig = lines[i : j + 1]
            nxt = lines[j + 1].strip() if j + 1 < len(lines) else ""
            has_doc = not sig[-1].rstrip().endswith("...") and nxt.startswith('"""')
            doc = None if has_doc else runtime_doc(cls if indent else None, name)
            if doc:
                sig[-1] = re.sub(r"\s*\.\.\.$", "", sig[-1])
                out.extend(sig)
                out.append(quoted(doc, indent + "    "))
            else:
                out.extend(sig)
            i = j + 1
            continue
        if m_attr and not lines[i + 1].strip().startswith('"""'):
            out.append(line)
            doc = runtime_doc(cls, m_attr.group(2))
            if doc:
                out.append(quoted(doc, m_attr.group(1)))
            i += 1
            continue
        if m_cls and i + 1 < len(lines) and not lines[i + 1].strip().startswith('"""'):
            out.append(line)
            doc = runtime_doc(cls, None)
            if doc:
                out.append(quoted(doc, "    "))
            i += 1
            continue
        out.append(line)
        i += 1
    STUB.write_text("\n".join(out) + "\n")


if __name__ == "__main__":
    sys.exit(main())
