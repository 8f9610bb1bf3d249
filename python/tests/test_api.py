"""The package's surface: every public name documented and in the type stubs."""

import ast
import inspect
from pathlib import Path

import ffsr

STUBS = Path(ffsr.__file__).with_name("_ffsr.pyi")


def public(cls):
    return sorted(a for a in vars(cls) if not a.startswith("_"))


def test_every_public_name_has_a_docstring():
    missing = []
    for name in ffsr.__all__:
        if name.startswith("__"):
            continue
        obj = getattr(ffsr, name)
        if not (obj.__doc__ or "").strip():
            missing.append(name)
        if inspect.isclass(obj):
            missing += [f"{name}.{a}" for a in public(obj)
                        if not (getattr(vars(obj)[a], "__doc__", None) or "").strip()]
    assert missing == []


def test_the_stubs_cover_the_module():
    """The installed stubs (and py.typed) declare every public function, class and member."""
    assert STUBS.exists() and STUBS.with_name("py.typed").exists()
    tree = ast.parse(STUBS.read_text())
    declared = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            declared[node.name] = {n.name for n in node.body if isinstance(n, ast.FunctionDef)}
        elif isinstance(node, ast.FunctionDef):
            declared[node.name] = set()
        elif isinstance(node, ast.AnnAssign):
            declared[node.target.id] = set()
    for name in ffsr.__all__:
        assert name in declared, name
        obj = getattr(ffsr, name)
        if inspect.isclass(obj) and not issubclass(obj, Exception):
            assert set(public(obj)) <= declared[name], (name, set(public(obj)) - declared[name])
