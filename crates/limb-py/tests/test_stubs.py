"""The type stub `_core.pyi` covers the extension and carries a docstring
for every public item (filled from the bindings' own by
scripts/stub_docs.py)."""

import ast
import inspect
import pathlib

import limb_mpc
import limb_mpc._core as core

STUB = pathlib.Path(limb_mpc.__file__).with_name("_core.pyi")


def stub_items():
    """(qualified name, docstring or None) of every public stub item."""
    tree = ast.parse(STUB.read_text())
    out = []
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)) and not node.name.startswith("_"):
            out.append((node.name, ast.get_docstring(node)))
        if isinstance(node, ast.ClassDef):
            body = node.body
            for k, item in enumerate(body):
                if isinstance(item, ast.FunctionDef) and not item.name.startswith("_"):
                    out.append((f"{node.name}.{item.name}", ast.get_docstring(item)))
                if isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name):
                    nxt = body[k + 1] if k + 1 < len(body) else None
                    doc = (
                        nxt.value.value
                        if isinstance(nxt, ast.Expr) and isinstance(getattr(nxt, "value", None), ast.Constant)
                        else None
                    )
                    out.append((f"{node.name}.{item.target.id}", doc))
    return out


def test_every_stub_item_has_a_docstring():
    missing = [name for name, doc in stub_items() if not doc]
    assert missing == []


def test_the_stub_covers_the_extension():
    names = {name for name, _ in stub_items()}
    for name in dir(core):
        if name.startswith("_"):
            continue
        obj = getattr(core, name)
        if inspect.isclass(obj) and issubclass(obj, BaseException):
            continue
        assert name in names, f"{name} is not in _core.pyi"
        if inspect.isclass(obj):
            for member in vars(obj):
                if not member.startswith("_"):
                    assert f"{name}.{member}" in names, f"{name}.{member} is not in _core.pyi"
