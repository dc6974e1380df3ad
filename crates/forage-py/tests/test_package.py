"""The installed package: a pip-installed abi3 wheel carrying its type stubs, stubs
that match the native module, and a docstring on everything public."""
import ast
import importlib
import importlib.metadata
import inspect
import pathlib
import sys

import forage
from forage import _forage

PKG = pathlib.Path(forage.__file__).parent
PUBLIC_MODULES = ["forage", "forage.vector", "forage.fuzzy", "forage.policy", "forage.parallel"]


def test_installed_by_pip_as_an_abi3_wheel():
    """scripts/python-tests.sh installs with `pip install ./crates/forage-py`: the
    package must come from the venv's site-packages with pip's record of its files,
    not from the source tree."""
    dist = importlib.metadata.distribution("forage")
    assert pathlib.Path(sys.prefix) in PKG.parents, PKG
    assert "crates" not in PKG.parts, f"imported from the source tree: {PKG}"
    files = {str(f) for f in dist.files}
    assert {"forage/_forage.pyi", "forage/py.typed", "forage/__init__.py"} <= files, files
    assert any(f.startswith("forage/_forage.abi3.") for f in files), files
    wheel = dist.read_text("WHEEL")
    assert "Tag: cp39-abi3-" in wheel, wheel
    assert set(dist.requires or []) >= {"numpy>=1.21", "gymnasium>=1.0"}


def _stub():
    """The classes and functions of _forage.pyi: {name: {member: arguments or None}}."""
    tree = ast.parse((PKG / "_forage.pyi").read_text())

    def args(fn: ast.FunctionDef):
        a = fn.args
        pos = a.posonlyargs + a.args
        defaults = [REQUIRED] * (len(pos) - len(a.defaults)) + list(a.defaults)
        defaults += [REQUIRED if d is None else d for d in a.kw_defaults]
        out = []
        for x, d in zip(pos + a.kwonlyargs, defaults):
            if x.arg in ("self", "cls"):
                continue
            if d is not REQUIRED:
                d = ast.literal_eval(d)
                d = ANY if d is Ellipsis else d
            out.append((x.arg, d))
        return out

    out = {}
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            out[node.name] = args(node)
        elif isinstance(node, ast.ClassDef):
            members = {}
            for m in node.body:
                if isinstance(m, ast.FunctionDef):
                    members[m.name] = None if any(
                        isinstance(d, ast.Name) and d.id == "property" for d in m.decorator_list
                    ) else args(m)
            out[node.name] = members
    return out


REQUIRED, ANY = object(), object()  # no default; the stub's `= ...`


def _check_args(obj, want, what):
    """obj's run-time signature has the stub's arguments in order, with its defaults."""
    got = [(n, REQUIRED if p.default is inspect.Parameter.empty else p.default)
           for n, p in inspect.signature(obj).parameters.items() if n not in ("self", "cls", "$self", "$cls")]
    assert [n for n, _ in got] == [n for n, _ in want], f"{what}: arguments {got} at run time, {want} in the stub"
    for (n, d), (_, w) in zip(got, want):
        ok = (d is not REQUIRED) if w is ANY else (d is w if w is REQUIRED else d == w)
        assert ok, f"{what}({n}): default {d!r} at run time, {w!r} in the stub"


def test_stubs_match_the_native_module():
    """Every public name of forage._forage is in the .pyi and nothing else is; each
    class has exactly the stub's public members, with the same argument names."""
    stub = _stub()
    runtime = {n for n in dir(_forage) if not n.startswith("_")}
    assert runtime == set(stub), f"only at run time: {runtime - set(stub)}; only in the stub: {set(stub) - runtime}"
    for name, want in stub.items():
        obj = getattr(_forage, name)
        if isinstance(want, list):
            _check_args(obj, want, name)
            continue
        if issubclass(obj, Exception):
            continue
        have = {n for n in vars(obj) if not n.startswith("_")}
        declared = {n for n in want if not n.startswith("_")}
        assert have == declared, f"{name}: only at run time {have - declared}, only in the stub {declared - have}"
        for member, stub_args in want.items():
            if member == "__init__":
                _check_args(obj, stub_args, name)
            elif stub_args is None:
                assert isinstance(inspect.getattr_static(obj, member), property) or \
                    type(inspect.getattr_static(obj, member)).__name__ == "getset_descriptor", f"{name}.{member}"
            else:
                _check_args(getattr(obj, member), stub_args, f"{name}.{member}")


def _public_objects():
    for modname in PUBLIC_MODULES:
        mod = importlib.import_module(modname)
        yield modname, mod
        names = getattr(mod, "__all__", None) or [n for n in vars(mod) if not n.startswith("_")]
        for n in names:
            obj = getattr(mod, n)
            if getattr(obj, "__module__", None) not in (modname, "forage._forage") or not callable(obj):
                continue
            yield f"{modname}.{n}", obj
            if inspect.isclass(obj):
                for m, member in vars(obj).items():
                    if m.startswith("_"):
                        continue
                    f = member.fget if isinstance(member, property) else member
                    f = getattr(f, "__func__", f)  # classmethod / staticmethod
                    if callable(f) or isinstance(member, property):
                        yield f"{modname}.{n}.{m}", f


def test_everything_public_has_a_docstring():
    # obj.__doc__, not inspect.getdoc: that would inherit gymnasium's docstrings.
    missing = [name for name, obj in _public_objects() if not (obj.__doc__ or "").strip()]
    native = []
    for name in dir(_forage):
        if name.startswith("_"):
            continue
        obj = getattr(_forage, name)
        if not (obj.__doc__ or "").strip():
            native.append(name)
        if inspect.isclass(obj):
            native += [f"{name}.{m}" for m, v in vars(obj).items()
                       if not m.startswith("_") and not (getattr(v, "__doc__", None) or "").strip()]
    assert not missing and not native, f"no docstring: {missing + native}"
