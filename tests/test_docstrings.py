"""Run-time documentation: every public item of ``singid`` has a docstring, and the extension's
docstrings are the text of its stub ``_singid.pyi`` (so ``help()`` and IDEs agree).

The stub is the source: after editing it, ``scripts/sync_docstrings.py`` copies its docstrings
into the Rust doc comments that pyo3 turns into ``__doc__``.
"""

from __future__ import annotations

import importlib.util
import inspect
import sys
from pathlib import Path
from types import ModuleType

import pytest

import singid
import singid._singid as ext

STUB = Path(ext.__file__).with_name("_singid.pyi")
SYNC_HINT = "edit python/singid/_singid.pyi, then run scripts/sync_docstrings.py and rebuild"


def _load_sync_script() -> ModuleType:
    """``scripts/sync_docstrings.py``, whose stub parser this test shares."""
    path = Path(__file__).resolve().parent.parent / "scripts" / "sync_docstrings.py"
    spec = importlib.util.spec_from_file_location("sync_docstrings", path)
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses resolve their module by name
    spec.loader.exec_module(module)
    return module


SYNC = _load_sync_script()


def stub_docstrings() -> dict[str, str]:
    """Cleaned docstring of every class, function and method of the stub, by qualified name."""
    return {item.qualname: item.doc for item in SYNC.stub_items(STUB)}


def stub_data_entries() -> dict[str, str]:
    """Module-level data of the stub with an attribute docstring, as numpy-style entries
    ``NAME : type`` followed by the indented docstring."""
    return {item.qualname: item.doc for item in SYNC.stub_data(STUB)}


STUB_DOCS = stub_docstrings()


def resolve(qualname: str) -> object:
    """The run-time object of the extension named ``qualname`` (descriptors, not their values)."""
    owner_name, _, member = qualname.rpartition(".")
    if not owner_name:
        return getattr(ext, qualname)
    owner = getattr(ext, owner_name)
    return inspect.getattr_static(owner, member)


def runtime_doc(obj: object) -> str | None:
    """The docstring Python shows for ``obj`` (a ``staticmethod`` shows its function's)."""
    if isinstance(obj, staticmethod):
        obj = obj.__func__
    doc = obj.__doc__
    return doc if isinstance(doc, str) else None


def public_api() -> list[tuple[str, object]]:
    """Every public item: the names of ``singid.__all__`` and of the pure-Python modules it
    re-exports from, and the public members (plus documented dunders) of each class."""
    items: dict[str, object] = {}
    sources = {getattr(getattr(singid, name), "__module__", None) for name in singid.__all__}
    pure = sorted(m for m in sources if m and m.startswith("singid.") and m != ext.__name__)
    modules: list[ModuleType] = [singid, *(sys.modules[m] for m in pure)]
    for module in modules:
        names = getattr(module, "__all__", [])
        for name in names:
            value = getattr(module, name)
            if inspect.isclass(value) or callable(value):
                items.setdefault(name, value)
        for name, value in vars(module).items():
            defined_here = getattr(value, "__module__", None) == module.__name__
            if not name.startswith("_") and defined_here and inspect.isclass(value):
                items.setdefault(name, value)
    for name, value in list(items.items()):
        if not inspect.isclass(value):
            continue
        for member, attribute in vars(value).items():
            documented_dunder = f"{name}.{member}" in STUB_DOCS
            if member.startswith("_") and not documented_dunder:
                continue
            routine = isinstance(attribute, (property, staticmethod, classmethod)) or callable(
                attribute
            )
            if routine or type(attribute).__name__ == "getset_descriptor":
                items[f"{name}.{member}"] = attribute
    return sorted(items.items())


PUBLIC = public_api()


def test_the_walk_sees_the_api() -> None:
    names = {name for name, _ in PUBLIC}
    # A handful of known items, so that an empty walk cannot pass.
    assert {"Robot", "Robot.analyze", "Analysis.A_unit", "Escape.qdot", "simulate"} <= names
    assert {"Simulation", "Simulation.displacement", "SingidError", "Servo.step"} <= names
    assert len(PUBLIC) > 120


@pytest.mark.parametrize(("name", "obj"), PUBLIC, ids=[name for name, _ in PUBLIC])
def test_every_public_item_has_a_docstring(name: str, obj: object) -> None:
    doc = runtime_doc(obj)
    assert doc is not None, f"{name} has no __doc__"
    assert doc.strip(), f"{name} has an empty __doc__"
    if inspect.isclass(obj):
        own = obj.__dict__.get("__doc__")
        assert isinstance(own, str), f"{name} inherits its docstring"
        assert own.strip(), f"{name} has an empty docstring"


@pytest.mark.parametrize(
    "name", [name for name, obj in PUBLIC if getattr(obj, "__module__", "singid") == "singid"]
)
def test_every_extension_item_is_documented_in_the_stub(name: str) -> None:
    owner = name.partition(".")[0]
    if not hasattr(ext, owner):
        pytest.skip(f"{name} is not part of the extension")
    assert name in STUB_DOCS, f"{name} has no docstring in {STUB.name}"


@pytest.mark.parametrize("name", sorted(STUB_DOCS))
def test_runtime_docstring_is_the_stubs(name: str) -> None:
    doc = runtime_doc(resolve(name))
    assert doc == STUB_DOCS[name], (
        f"{name}: the run-time docstring differs from the stub; {SYNC_HINT}"
    )


def test_module_docstring_lists_the_stubs_data() -> None:
    doc = ext.__doc__
    assert doc
    entries = stub_data_entries()
    assert {"CLASS_NAMES", "__version__"} <= set(entries)
    data = doc[doc.index("\nData\n----\n") + 1 :]
    assert data == "\n".join(["Data", "----", *entries.values()]), SYNC_HINT


@pytest.mark.parametrize(
    ("qualname", "parameters"),
    [
        ("Robot.analyze", ["self", "q", "task", "threshold", "partition", "rank_rtol"]),
        ("Robot.jacobian", ["self", "q", "frame"]),
        ("Robot.catalog", ["name", "params"]),
        (
            "Robot.from_dh",
            ["a", "alpha", "d", "theta", "joint_types", "convention", "names", "limits", "name"],
        ),
        ("ReachableCone.coverage", ["self", "samples"]),
        ("Servo.step", ["self", "q", "twist", "dt"]),
        ("catalog_names", []),
    ],
)
def test_signatures_are_visible(qualname: str, parameters: list[str]) -> None:
    obj = resolve(qualname)
    if isinstance(obj, staticmethod):
        obj = obj.__func__
    assert callable(obj)
    signature = inspect.signature(obj)
    assert list(signature.parameters) == parameters


def test_servo_constructor_signature() -> None:
    signature = inspect.signature(singid.Servo)
    assert list(signature.parameters)[:2] == ["robot", "task"]
    assert signature.parameters["task"].kind is inspect.Parameter.KEYWORD_ONLY
    assert signature.parameters["band"].default == pytest.approx(2e-2)
