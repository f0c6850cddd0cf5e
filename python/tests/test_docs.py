"""Every public function, method and property of the module has a docstring and a stub."""

import ast
import inspect
import os

import ecotraj

STUB = os.path.join(os.path.dirname(ecotraj.__file__), "_ecotraj.pyi")


def stub_names():
    tree = ast.parse(open(STUB).read())
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        if isinstance(node, ast.ClassDef):
            for sub in node.body:
                if isinstance(sub, ast.FunctionDef):
                    names.add(f"{node.name}.{sub.name}")
    return names


def public_members():
    for name in ecotraj.__all__:
        obj = getattr(ecotraj, name)
        if name == "__version__":
            continue
        yield name, obj
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            for attr, member in vars(obj).items():
                if not attr.startswith("__"):
                    yield f"{name}.{attr}", member


def test_docstrings_and_stubs():
    stubs = stub_names()
    for name, obj in public_members():
        assert (getattr(obj, "__doc__", None) or "").strip(), f"{name} has no docstring"
        assert name in stubs, f"{name} is not in _ecotraj.pyi"
