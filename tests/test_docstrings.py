"""Every public function and class documents its parameters (numpydoc), so that ``help()`` tells the units.

A public name is one in a module's ``__all__`` (every module has one).  A function or method
with parameters other than ``self``/``cls`` needs a ``Parameters`` section naming each of them, and a function, or a method with
parameters, that returns something needs a ``Returns`` (or ``Yields``) section (a method
without parameters may say what it returns in its summary line).  A class documents its constructor's
parameters (dataclass fields included) in ``Parameters`` or ``Attributes``, its own or a
base class's; a method that overrides a documented one may inherit its docstring.
"""
from __future__ import annotations

import importlib
import inspect
import re
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "urva_exudyn"


def module_names() -> list[str]:
    names = []
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def sections(doc: str) -> dict[str, str]:
    """numpydoc sections: title -> body."""
    out, title, lines = {}, None, []
    raw = doc.splitlines()
    for i, line in enumerate(raw):
        nxt = raw[i + 1] if i + 1 < len(raw) else ""
        if line.strip() and re.fullmatch(r"\s*-{3,}\s*", nxt) and len(nxt.strip()) >= len(line.strip()) - 1:
            if title:
                out[title] = "\n".join(lines)
            title, lines = line.strip(), []
        elif not re.fullmatch(r"\s*-{3,}\s*", line):
            lines.append(line)
    if title:
        out[title] = "\n".join(lines)
    return out


def documented_names(body: str) -> set[str]:
    names = set()
    for line in body.splitlines():
        m = re.match(r"^\s*(\*{0,2}[A-Za-z_][\w, *]*?)\s*(:|$)", line)
        if m and not line.startswith(" " * 8):
            for part in m.group(1).split(","):
                names.add(part.strip().lstrip("*"))
    return names


def parameters_of(obj) -> list[str]:
    try:
        signature = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    params = [p for p in signature.parameters.values() if p.name not in ("self", "cls")]
    if inspect.isclass(obj) and all(p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD) for p in params):
        return []   # no constructor of its own (a protocol, an abstract base)
    return [p.name for p in params]


def returns_something(func) -> bool:
    annotation = inspect.signature(func).return_annotation
    if annotation in (None, "None"):
        return False
    if annotation is inspect.Signature.empty:
        try:
            source = inspect.getsource(func)
        except (OSError, TypeError):
            return False
        return bool(re.search(r"^\s+(return|yield)\s+\S", source, re.M))
    return True


def problems_of(name: str, obj) -> list[str]:
    doc = inspect.getdoc(obj) or ""
    if not doc:
        return [f"{name}: no docstring"]
    found = sections(doc)
    out = []
    wanted = parameters_of(obj)
    if inspect.isclass(obj):
        # fields inherited from a documented base class are documented there
        body = "\n".join(section for klass in obj.__mro__ if klass.__module__.startswith("urva_exudyn")
                          for title, section in sections(inspect.getdoc(klass) or "").items()
                          if title in ("Parameters", "Attributes"))
    else:
        body = found.get("Parameters", "")
    if wanted:
        listed = documented_names(body)
        missing = [p for p in wanted if p not in listed]
        if missing:
            out.append(f"{name}: parameters not documented: {', '.join(missing)}")
    # a method without parameters may say what it returns in its summary line
    needs_returns = inspect.isfunction(obj) and (wanted or "." not in obj.__qualname__)
    if needs_returns and returns_something(obj) and not ({"Returns", "Yields"} & set(found)):
        out.append(f"{name}: no Returns section")
    return out


def public_objects(module_name: str):
    module = importlib.import_module(module_name)
    names = getattr(module, "__all__", None)
    assert names is not None, f"{module_name} has no __all__"
    for name in names:
        obj = getattr(module, name)
        home = getattr(obj, "__module__", None)
        if home != module_name and module_name != "urva_exudyn" and not module_name.endswith("__init__"):
            # a re-export is checked where it is defined
            if home and home.startswith("urva_exudyn"):
                continue
        if inspect.isfunction(obj) or inspect.isclass(obj):
            yield f"{module_name}.{name}", obj
            if inspect.isclass(obj):
                for attr, member in vars(obj).items():
                    if attr.startswith("_") or not inspect.isfunction(member):
                        continue
                    # an override without a docstring inherits its base's (inspect.getdoc)
                    yield f"{module_name}.{name}.{attr}", getattr(obj, attr)


@pytest.mark.parametrize("module_name", module_names())
def test_public_names_document_their_parameters(module_name):
    problems = []
    for name, obj in public_objects(module_name):
        problems += problems_of(name, obj)
    assert not problems, "\n".join(problems)
