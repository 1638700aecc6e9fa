"""The error contract: bad input raises the package's own error class (a `ValueError` subclass), never a builtin.

Every ``raise`` statement of the packages is read (ast, nothing run); a builtin exception raised by name fails the
test unless it is an ``OSError`` (a file that is missing or cannot be written: the condition, not a value, which
callers catch by its standard name and the CLI reports as one line too) or listed below with its reason.
"""

from __future__ import annotations

import ast
import builtins
import importlib
from pathlib import Path

from evaluation.errors import EvaluationError
from experiments.errors import ExperimentError
from pepper_sim.errors import PepperSimError
from vae.errors import VaeError
from validation import Validated

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("validation", "pepper_sim", "vae", "evaluation", "experiments")
PACKAGE_ERRORS = {"pepper_sim": PepperSimError, "vae": VaeError, "evaluation": EvaluationError,
                  "experiments": ExperimentError}
# (module file, function, exception): builtins raised for something other than input, and why.
NOT_INPUT = {
    # a class definition without its package error: a programming fault found at import, before any input
    ("validation/__init__.py", "__init_subclass__", "TypeError"),
    # a structure template the code itself wrote wrongly: a programming fault, whatever the document holds
    ("validation/__init__.py", "conforms", "TypeError"),
    # out of memory stays a MemoryError (the CLI's one line for it), re-raised with the file's name added
    ("pepper_sim/files/motion_file.py", "read_motions", "MemoryError"),
}
BUILTIN_EXCEPTIONS = {name for name, value in vars(builtins).items()
                      if isinstance(value, type) and issubclass(value, BaseException)}


def _raised_name(node: ast.Raise) -> str | None:
    """The name of the class a ``raise`` statement names (``raise X(...)`` or ``raise X``), if it names one."""
    exc = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
    if isinstance(exc, ast.Name):
        return exc.id
    return exc.attr if isinstance(exc, ast.Attribute) else None


def _builtin_raises(path: Path) -> list[tuple[str, str, int]]:
    """(function, exception, line) of each builtin exception a module raises by name."""
    found = []

    def visit(node: ast.AST, function: str) -> None:
        for child in ast.iter_child_nodes(node):
            name = child.name if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef) else function
            if isinstance(child, ast.Raise) and child.exc is not None:
                raised = _raised_name(child)
                if raised in BUILTIN_EXCEPTIONS:
                    found.append((name, raised, child.lineno))
            visit(child, name)

    visit(ast.parse(path.read_text(encoding="utf-8")), "<module>")
    return found


def test_no_package_raises_a_builtin_exception_for_input() -> None:
    bad = []
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            rel = path.relative_to(ROOT).as_posix()
            for function, exc, line in _builtin_raises(path):
                if issubclass(getattr(builtins, exc), OSError) or (rel, function, exc) in NOT_INPUT:
                    continue
                bad.append(f"{rel}:{line} {function}: raise {exc}")
    assert not bad, "raise the package's error class instead:\n" + "\n".join(bad)


def test_the_walk_sees_bare_raises(tmp_path: Path) -> None:
    source = tmp_path / "m.py"
    source.write_text("def f(x):\n    if x:\n        raise ValueError('x')\n    raise builtins.KeyError\n"
                      "def g():\n    raise PepperSimError('ok')\n")
    assert _builtin_raises(source) == [("f", "ValueError", 3), ("f", "KeyError", 4)]


def _subclasses(cls: type) -> set[type]:
    return {c for sub in cls.__subclasses__() for c in {sub, *_subclasses(sub)}}


def test_every_validated_config_raises_its_own_package_error() -> None:
    for package in PACKAGES[1:]:
        for path in sorted((ROOT / package).rglob("*.py")):
            importlib.import_module(path.relative_to(ROOT).with_suffix("").as_posix().replace("/", ".")
                                    .removesuffix(".__init__"))
    configs = {c for c in _subclasses(Validated) if c.__module__.split(".")[0] in PACKAGE_ERRORS}
    assert {"LeadIn", "ServoGains", "ServoTuning", "SafetyLimits", "ModelConfig", "RunConfig"} <= {
        c.__name__ for c in configs}
    for cls in configs:
        assert issubclass(cls.error, PACKAGE_ERRORS[cls.__module__.split(".")[0]]), (cls, cls.error)
