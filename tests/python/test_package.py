"""The package around the extension: umbra re-exports umbra._umbra, every
public callable has a docstring, and the type stubs (python/umbra/_umbra.pyi)
name exactly what the extension has.
"""
import ast
import inspect
import os
import subprocess
import sys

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


def split_top_level(text):
    """Split at commas outside brackets (types like List[int] hold commas)."""
    parts, depth, cur = [], 0, ""
    for ch in text:
        depth += ch in "[(" and 1 or ch in "])" and -1 or 0
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
        else:
            cur += ch
    return [p.strip() for p in parts + [cur] if p.strip()]


def bound_signatures(obj, name):
    """Each overload's parameters (name, has a default) from pybind11's docstring, self left out."""
    sigs = []
    for line in (obj.__doc__ or "").splitlines():
        line = line.strip()
        if line[:1].isdigit() and ". " in line:
            line = line.split(". ", 1)[1]
        if not line.startswith(name + "(") or line.startswith(name + "(*args"):
            continue
        inner = line[len(name) + 1:line.rindex(") ->")]
        params = [(p.split(":")[0].strip(), "=" in p) for p in split_top_level(inner)]
        sigs.append(tuple(p for p in params if p[0] != "self"))
    return sigs


def stub_signature(fn):
    args = [a for a in fn.args.args if a.arg != "self"]
    defaults = [False] * (len(args) - len(fn.args.defaults)) + [True] * len(fn.args.defaults)
    return tuple((a.arg, d) for a, d in zip(args, defaults))


def test_stub_signatures_equal_the_bound_ones():
    # The stubs' parameter names, their order and which have defaults are the
    # ones pybind11 binds (py::arg), overload by overload, so keyword calls
    # type-check as they run. (stubtest cannot see these: pybind11 functions
    # have no inspectable signature.)
    tree = stub_tree()
    scopes = [(ext, tree.body)] + [(getattr(ext, n.name), n.body) for n in tree.body if isinstance(n, ast.ClassDef)]
    checked = 0
    for owner, body in scopes:
        stubs = {}
        for item in body:
            decorators = {getattr(d, "id", getattr(d, "attr", None)) for d in item.decorator_list} \
                if isinstance(item, ast.FunctionDef) else set()
            if isinstance(item, ast.FunctionDef) and "property" not in decorators:
                stubs.setdefault(item.name, []).append(stub_signature(item))
        for name, sigs in stubs.items():
            runtime = getattr(owner, name)
            if name == "__init__" and bound_init(owner) is None:
                continue
            assert sorted(sigs) == sorted(bound_signatures(runtime, name)), (owner, name)
            checked += 1
    assert checked >= 25


def test_py_typed_marker_is_shipped():
    assert os.path.exists(os.path.join(os.path.dirname(umbra.__file__), "py.typed"))
    assert os.path.exists(os.path.join(os.path.dirname(umbra.__file__), "_umbra.pyi"))


@pytest.mark.parametrize("name", ["Engine", "RoadNetwork", "Route", "EngineConfig", "Scenario", "Replay"])
def test_class_docstrings_are_not_pybind_defaults(name):
    doc = getattr(umbra, name).__doc__
    assert doc and "pybind11" not in doc and len(doc) > 20


# A client typed against the stubs: mypy --strict must accept it.
TYPED_USE = '''
import numpy as np
import umbra
from umbra import commonroad_io as cio

sc = umbra.read_commonroad("x.xml")
net = umbra.RoadNetwork(sc)
route = umbra.plan_route(net, sc)
route2 = umbra.plan_route(net, (0.0, 0.0, 0.1), goal=(1.0, 2.0), goal_lanelets=[3])
eng = umbra.Engine(net, umbra.EngineConfig.from_profile("strict"), dt=sc.dt, max_obstacles=4)
eng.set_reference(route)
eng.set_reference(np.zeros((3, 2)), [0])
r = eng.step([0.0, 0.0, 0.0, 1.0], sc.obstacles_at(0), step=0)
horizon: int = eng.horizon_steps
risk = eng.assess(np.zeros((2, horizon, 4)))
first: int = cio.phantom_obstacles(eng)[0].occupancy_set[0].time_step + 1
preds = cio.prediction_dicts(eng)
cfg = umbra.EngineConfig()
cfg.safety.r_max = 0.2
lanes: list[int] = route2.lanes
last: int | None = eng.last_step
'''


def run_mypy(args, tmp_path):
    pytest.importorskip("mypy", reason="mypy (Debian: mypy) checks the stubs")
    env = dict(os.environ, PYTHONPATH=os.path.dirname(os.path.dirname(umbra.__file__)))
    p = subprocess.run([sys.executable, "-m"] + args, capture_output=True, text=True, env=env, cwd=tmp_path)
    assert p.returncode == 0, p.stdout + p.stderr
    return p.stdout


def test_stubtest_agrees_with_the_extension(tmp_path):
    # Names, kinds, parameters and defaults of the stubs against the extension
    # at run time; only pybind11's machinery is allowed to differ.
    allow = os.path.join(os.path.dirname(__file__), "stubtest_allowlist.txt")
    run_mypy(["mypy.stubtest", "umbra._umbra", "--allowlist", allow], tmp_path)


def test_mypy_strict_accepts_typed_use(tmp_path):
    (tmp_path / "use.py").write_text(TYPED_USE)
    run_mypy(["mypy", "--strict", "--cache-dir", str(tmp_path / "cache"), "use.py"], tmp_path)
    run_mypy(["mypy", "--cache-dir", str(tmp_path / "cache"), "-p", "umbra"], tmp_path)
