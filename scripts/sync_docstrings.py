#!/usr/bin/env python3
"""Copy the docstrings of ``python/singid/_singid.pyi`` into the binding's Rust doc comments.

The stub is the one source of the Python documentation of ``singid._singid``. pyo3 turns the
``///`` comments of ``#[pyclass]`` structs, ``#[pymethods]`` functions and getters and
``#[pyfunction]``s, and the doc argument of ``create_exception!``, into ``__doc__`` at run time;
this script writes the stub's text there, so that ``help()`` and IDEs show the same thing.
``tests/test_docstrings.py`` compares the two on the built module.

Usage: ``scripts/sync_docstrings.py`` rewrites the Rust sources in place; ``--check`` only reports
the items whose Rust text differs and exits 1 if there is one. ``--sources DIR`` and ``--stub``
name other files (the defaults are the repository's). Items with no doc comment to write (a class
made at run time by calling ``type``) are listed; their text is kept equal by hand.
"""

from __future__ import annotations

import argparse
import ast
import inspect
import re
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STUB = ROOT / "python" / "singid" / "_singid.pyi"
SOURCES = ROOT / "crates" / "singid-py" / "src"
ITEM_INDENT = {"class": "", "function": "", "method": "    "}


@dataclass(frozen=True)
class Item:
    """One documented item of the stub: its qualified Python name and its cleaned docstring."""

    qualname: str
    doc: str


def stub_items(stub: Path) -> list[Item]:
    """Every class, function and method of the stub that carries a docstring."""
    tree = ast.parse(stub.read_text(encoding="utf-8"))
    items: list[Item] = []
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            doc = ast.get_docstring(node)
            if doc:
                items.append(Item(node.name, doc))
            for member in node.body:
                if isinstance(member, ast.FunctionDef) and (doc := ast.get_docstring(member)):
                    items.append(Item(f"{node.name}.{member.name}", doc))
        elif isinstance(node, ast.FunctionDef) and (doc := ast.get_docstring(node)):
            items.append(Item(node.name, doc))
    return items


def stub_data(stub: Path) -> list[Item]:
    """Module-level data of the stub with an attribute docstring (``NAME: type`` then a string),
    as the numpy-style entries ``NAME : type`` of the module docstring's Data section."""
    body = ast.parse(stub.read_text(encoding="utf-8")).body
    items: list[Item] = []
    for node, after in zip(body, body[1:]):
        if (
            isinstance(node, ast.AnnAssign)
            and isinstance(node.target, ast.Name)
            and isinstance(after, ast.Expr)
            and isinstance(after.value, ast.Constant)
            and isinstance(after.value.value, str)
        ):
            text = inspect.cleandoc(after.value.value).replace("\n", "\n    ")
            items.append(
                Item(
                    node.target.id, f"{node.target.id} : {ast.unparse(node.annotation)}\n    {text}"
                )
            )
    return items


def data_section(stub: Path) -> str:
    """The Data section of the module docstring."""
    return "\n".join(["Data", "----", *(item.doc for item in stub_data(stub))])


def doc_comment(doc: str, indent: str) -> list[str]:
    """``doc`` as ``///`` lines; pyo3 strips the one space after ``///``."""
    return [f"{indent}///{' ' + line if line else ''}\n" for line in doc.split("\n")]


def rust_string(doc: str) -> str:
    """``doc`` as a Rust string literal."""
    escaped = doc.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    return f'"{escaped}"'


def item_start(lines: list[str], at: int, indent: str) -> int:
    """First line of the doc comments and attributes that precede the item line ``at``."""
    start = at
    while start > 0:
        line = lines[start - 1]
        stripped = line.strip()
        if not stripped or not line.startswith(indent):
            break
        at_item_level = line.startswith(indent) and not line[len(indent)].isspace()
        if at_item_level and not stripped.startswith(("//", "#[", ")")):
            break
        start -= 1
    return start


def replace_doc(lines: list[str], at: int, indent: str, doc: str) -> bool:
    """Put ``doc`` as the doc comment of the item at line ``at``; whether anything changed."""
    start = item_start(lines, at, indent)
    head = lines[start:at]
    kept = [line for line in head if not line.lstrip().startswith("///")]
    new = doc_comment(doc, indent) + kept
    if new == head:
        return False
    lines[start:at] = new
    return True


class Sources:
    """The binding's Rust files, with the positions of the items that hold Python docs."""

    def __init__(self, directory: Path) -> None:
        self.files = {
            path: path.read_text(encoding="utf-8") for path in sorted(directory.glob("*.rs"))
        }
        self.changed: set[Path] = set()

    def _lines(self, path: Path) -> list[str]:
        return self.files[path].splitlines(keepends=True)

    def _store(self, path: Path, lines: list[str]) -> None:
        text = "".join(lines)
        if text != self.files[path]:
            self.files[path] = text
            self.changed.add(path)

    def set_class_doc(self, name: str, doc: str) -> bool | None:
        """Set the doc of ``#[pyclass(name = "...")]`` or of a ``create_exception!``."""
        attribute = re.compile(rf'^#\[pyclass\(.*\bname = "{re.escape(name)}"')
        for path in self.files:
            lines = self._lines(path)
            for at, line in enumerate(lines):
                if attribute.match(line):
                    struct = next(
                        i for i in range(at, len(lines)) if lines[i].startswith("pub struct")
                    )
                    changed = replace_doc(lines, struct, "", doc)
                    self._store(path, lines)
                    return changed
        exception = re.compile(
            rf'(create_exception!\(\s*\w+,\s*{re.escape(name)},\s*\w+,\s*)"(?:[^"\\]|\\.)*"(\s*\);)'
        )
        for path, text in self.files.items():
            match = exception.search(text)
            if match:
                new = (
                    text[: match.start()]
                    + match[1]
                    + rust_string(doc)
                    + match[2]
                    + text[match.end() :]
                )
                self._store(path, new.splitlines(keepends=True))
                return new != text
        return None

    def set_method_doc(self, class_name: str, method: str, doc: str) -> bool | None:
        """Set the doc of ``method`` in the ``#[pymethods]`` block of the class."""
        attribute = re.compile(rf'^#\[pyclass\(.*\bname = "{re.escape(class_name)}"')
        for path in self.files:
            lines = self._lines(path)
            struct = None
            for at, line in enumerate(lines):
                if attribute.match(line):
                    struct = next(
                        lines[i].split()[2]
                        for i in range(at, len(lines))
                        if lines[i].startswith("pub struct")
                    )
                    break
            if struct is None:
                continue
            for at, line in enumerate(lines):
                if line.rstrip() == f"impl {struct} {{" and lines[at - 1].strip() == "#[pymethods]":
                    end = next(i for i in range(at, len(lines)) if lines[i].rstrip() == "}")
                    fn = re.compile(rf"^    (pub(\(crate\))? )?fn {re.escape(method)}\b")
                    for i in range(at, end):
                        if fn.match(lines[i]):
                            changed = replace_doc(lines, i, "    ", doc)
                            self._store(path, lines)
                            return changed
        return None

    def set_function_doc(self, name: str, doc: str) -> bool | None:
        """Set the doc of the ``#[pyfunction]`` exported as ``name`` (a leading ``_`` is the
        module's private name for it)."""
        fn = re.compile(rf"^(pub(\(crate\))? )?fn {re.escape(name.lstrip('_'))}\b")
        for path in self.files:
            lines = self._lines(path)
            for at, line in enumerate(lines):
                if fn.match(line) and "#[pyfunction]" in "".join(
                    lines[item_start(lines, at, "") : at]
                ):
                    changed = replace_doc(lines, at, "", doc)
                    self._store(path, lines)
                    return changed
        return None

    def set_module_data(self, section: str) -> bool | None:
        """Replace the Data section (from the line ``Data`` on) of the ``#[pymodule]`` doc."""
        for path in self.files:
            lines = self._lines(path)
            for at, line in enumerate(lines):
                if line.strip() == "#[pymodule]":
                    start = item_start(lines, at, "")
                    head = [line for line in lines[start:at] if line.startswith("///")]
                    intro = [line[3:].removeprefix(" ").rstrip("\n") for line in head]
                    if "Data" in intro:
                        intro = intro[: intro.index("Data")]
                    while intro and not intro[-1]:
                        intro.pop()
                    doc = "\n".join([*intro, "", section]) if intro else section
                    changed = replace_doc(lines, at, "", doc)
                    self._store(path, lines)
                    return changed
        return None

    def write(self) -> None:
        for path in self.changed:
            path.write_text(self.files[path], encoding="utf-8")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--check", action="store_true", help="report differences, change nothing")
    parser.add_argument("--stub", type=Path, default=STUB)
    parser.add_argument("--sources", type=Path, default=SOURCES)
    args = parser.parse_args()
    sources = Sources(args.sources)
    differing: list[str] = []
    missing: list[str] = []
    for item in stub_items(args.stub):
        owner, _, member = item.qualname.rpartition(".")
        if not owner:
            changed = sources.set_class_doc(item.qualname, item.doc)
            if changed is None:
                changed = sources.set_function_doc(item.qualname, item.doc)
        else:
            changed = sources.set_method_doc(owner, member, item.doc)
        if changed is None:
            missing.append(item.qualname)
        elif changed:
            differing.append(item.qualname)
    changed = sources.set_module_data(data_section(args.stub))
    if changed is None:
        missing.append("the #[pymodule] docstring")
    elif changed:
        differing.append("module docstring (Data)")
    for name in missing:
        # A class made at run time (such as one with two bases, built by calling `type`) has
        # no doc comment to write: its docstring is kept equal by hand, and the test checks it.
        print(f"not written (no doc comment or create_exception! for it): {name}", file=sys.stderr)
    for name in differing:
        print(f"{'differs' if args.check else 'updated'}: {name}")
    if not args.check:
        sources.write()
    return 1 if args.check and differing else 0


if __name__ == "__main__":
    sys.exit(main())
