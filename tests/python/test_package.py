"""The package around the extension: umbra re-exports umbra._umbra, every
public callable has a docstring, and the type stubs (python/umbra/_umbra.pyi)
name exactly what the extension has.
"""
import ast
import inspect
import os

import pytest

import umbra
import umbra._umbra as ext
import umbra.commonroad_io as cio


def stub_path():
    # The stub beside the extension (build/python/umbra or an installed
    # package); python/umbra/ of the checkout otherwise.
    here = os.path.join(os.path.dirname(ext.__file__), "_umbra.pyi")
    if os.path.exists(here):
        return here
    src = os.environ.get("UMBRA_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
    return os.path.join(src, "python", "umbra", "_umbra.pyi")


def public(names):
    return {n for n in names if not n.startswith("_")}


def stub_tree():
    with open(stub_path()) as f:
        return ast.parse(f.read())


def stub_names():
    """Top-level names -> set of member names (None for functions, variables)."""
    out = {}
    for node in stub_tree().body:
        if isinstance(node, ast.ClassDef):
            members = set()
            for item in node.body:
                if isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    members.add(item.name)
                elif isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name):
                    members.add(item.target.id)
            out[node.name] = members
        elif isinstance(node, ast.FunctionDef):
            out[node.name] = None
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out[node.target.id] = None
        elif isinstance(node, ast.Assign):
            for t in node.targets:
                if isinstance(t, ast.Name):
                    out[t.id] = None
    return out


def bound_init(cls):
    """The class's pybind11 constructor, None without one (object's slot wrapper)."""
    init = vars(cls).get("__init__")
    return None if init is None or type(init).__name__ == "wrapper_descriptor" else init


def class_members(cls):
    """Public attributes a class defines itself (methods, properties, fields), plus a bound __init__."""
    names = public(vars(cls))
    if bound_init(cls) is not None:
        names.add("__init__")
    return names


def test_package_reexports_the_extension():
    assert umbra.Engine is ext.Engine and umbra.read_commonroad is ext.read_commonroad
    assert set(umbra.__all__) == public(dir(ext))
    for name in public(dir(ext)):
        assert getattr(umbra, name) is getattr(ext, name), name
    assert umbra.__version__ == ext.__version__ and umbra.__version__.count(".") == 2
    assert ext.__name__ == "umbra._umbra"


def test_every_public_callable_has_a_docstring():
    missing = []
    for name in public(dir(ext)):
        obj = getattr(ext, name)
        if not (obj.__doc__ or "").strip():
            missing.append(name)
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            for member, value in vars(obj).items():
                if member.startswith("_") and not (member == "__init__" and bound_init(obj)):
                    continue
                doc = getattr(value, "__doc__", None)
                if isinstance(value, staticmethod):
                    doc = value.__func__.__doc__
                # pybind11 puts the signature first; the text after it must be there.
                text = "\n".join(line for line in (doc or "").splitlines()
                                 if line.strip() and not line.lstrip().startswith(member + "(")
                                 and not line.lstrip().startswith("Overloaded function")
                                 and not (line.lstrip()[:2].isdigit() or line.lstrip()[:1].isdigit()))
                if not text.strip():
                    missing.append(f"{name}.{member}")
    assert not missing, "no docstring: " + ", ".join(sorted(missing))


def test_adapter_functions_have_docstrings():
    missing = [n for n in cio.__all__ if not (getattr(cio, n).__doc__ or "").strip()]
    assert not missing, missing


def test_help_reads_well():
    text = pydoc_text(umbra.Engine)
    for piece in ("grid engine", "step(self", "phantoms(self", "predictions", "assess(self", "horizon_steps"):
        assert piece in text, piece


def pydoc_text(obj):
    import pydoc
    return pydoc.render_doc(obj, renderer=pydoc.plaintext)


def test_stub_names_match_the_extension():
    stubs = stub_names()
    assert public(stubs) == public(dir(ext)), sorted(public(stubs) ^ public(dir(ext)))
    assert "__version__" in stubs
    for name in public(dir(ext)):
        obj = getattr(ext, name)
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            stub_members = stubs[name] or set()
            assert class_members(obj) == stub_members, (name, sorted(class_members(obj) ^ stub_members))
        elif inspect.isclass(obj):
            assert stubs[name] is not None, name  # the exception is a class in the stubs too
        else:
            assert stubs[name] is None, name


def test_stub_signatures_name_the_bound_arguments():
    # Each stub method's parameters are the keyword names pybind11 binds
    # (py::arg), so keyword calls type-check as they run.
    tree = stub_tree()
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    checked = 0
    for cname, node in classes.items():
        cls = getattr(ext, cname)
        for item in node.body:
            if not isinstance(item, ast.FunctionDef) or item.name.startswith("__"):
                continue
            decorators = {getattr(d, "id", getattr(d, "attr", None)) for d in item.decorator_list}
            if "property" in decorators or "overload" in decorators:
                continue
            args = [a.arg for a in item.args.args if a.arg != "self"]
            doc = getattr(cls, item.name).__doc__ or ""
            signature = doc.splitlines()[0] if doc else ""
            for a in args:
                assert f"{a}:" in signature, (cname, item.name, a, signature)
            checked += 1
    for item in tree.body:  # module functions (plan_route's overloads are checked by name only)
        if isinstance(item, ast.FunctionDef) and not item.decorator_list:
            signature = (getattr(ext, item.name).__doc__ or "").splitlines()[0]
            for a in item.args.args:
                assert f"{a.arg}:" in signature, (item.name, a.arg, signature)
            checked += 1
    assert checked >= 16


def test_py_typed_marker_is_shipped():
    assert os.path.exists(os.path.join(os.path.dirname(umbra.__file__), "py.typed"))
    assert os.path.exists(os.path.join(os.path.dirname(umbra.__file__), "_umbra.pyi"))


@pytest.mark.parametrize("name", ["Engine", "RoadNetwork", "Route", "EngineConfig", "Scenario", "Replay"])
def test_class_docstrings_are_not_pybind_defaults(name):
    doc = getattr(umbra, name).__doc__
    assert doc and "pybind11" not in doc and len(doc) > 20
