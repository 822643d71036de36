"""The type stub `_core.pyi` covers the extension and carries a docstring
for every public item (filled from the bindings' own by
scripts/stub_docs.py)."""

import ast
import inspect
import pathlib
import subprocess
import sys
import tempfile

import pytest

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


# The type checks need mypy (the test extra); without it they are skipped.
PYPROJECT = pathlib.Path(__file__).resolve().parent.parent / "pyproject.toml"
ALLOWLIST = pathlib.Path(__file__).resolve().parent / "stubtest_allowlist.txt"


def _mypy(*args):
    pytest.importorskip("mypy")
    done = subprocess.run(
        [sys.executable, "-m", *args], capture_output=True, text=True, cwd=tempfile.gettempdir(), timeout=600
    )
    return done.returncode, done.stdout + done.stderr


def test_stubtest_finds_the_stub_true_to_the_extension():
    """Every class, function, method and parameter of `_core.pyi` as the
    extension has it (names, kinds, defaults; classes `@final`, constructors
    as `__new__`, as PyO3 makes them), but what stubtest_allowlist.txt lists
    with its reason. PyO3's classes are all disjoint bases, which `@final`
    already implies for a user: that check is off."""
    code, out = _mypy(
        "mypy.stubtest",
        "limb_mpc._core",
        "--mypy-config-file",
        str(PYPROJECT),
        "--allowlist",
        str(ALLOWLIST),
        "--ignore-disjoint-bases",
        "--concise",
    )
    assert code == 0, out


def test_the_installed_package_type_checks():
    """mypy on the package as installed (its `py.typed` says it is typed),
    with the options of pyproject.toml's [tool.mypy]."""
    code, out = _mypy("mypy", "-p", "limb_mpc", "--config-file", str(PYPROJECT))
    assert code == 0, out
