"""One owner per fact, checked on the source: a public name is defined in one module only,
and the time scale τ = k t / (2N) is written out only in :mod:`kinsieve.timescale`.

These read the package's source, as a reviewer would: a second definition of a public name
(the same word for two things, or one fact kept in two places) or another copy of the τ
formula is what they catch.
"""

from __future__ import annotations

import ast
import io
import re
import tokenize
from collections import defaultdict
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "python" / "kinsieve"


def _public_modules() -> dict[str, Path]:
    """Modules of the package whose names are public: no part of the path starts with ``_``
    (a package's ``__init__`` counts as the package)."""
    modules = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        parts = parts[:-1] if parts[-1] == "__init__" else parts
        if not any(part.startswith("_") for part in parts):
            modules[".".join(parts)] = path
    return modules


def _overload(node: ast.AST) -> bool:
    decorators = getattr(node, "decorator_list", [])
    return any(getattr(d, "id", getattr(d, "attr", None)) == "overload" for d in decorators)


def _defined(path: Path) -> set[str]:
    """Public names a module defines at its top level (functions, classes, constants; not
    imports, type variables or ``@overload`` signatures)."""
    names = set()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            if not _overload(node):
                names.add(node.name)
        elif isinstance(node, ast.Assign | ast.AnnAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            value = node.value
            type_variable = isinstance(value, ast.Call) and getattr(value.func, "id", "") in (
                "TypeVar",
                "ParamSpec",
            )
            if not type_variable:
                names.update(t.id for t in targets if isinstance(t, ast.Name))
    return {name for name in names if not name.startswith("_")}


#: Module-level protocol names: each names the same operation on its own module's type (a
#: scene file, a grid file), as ``json.load`` and ``tomllib.load`` do.
_PROTOCOL = {"load", "loads", "from_dict", "to_dict"}


def test_no_public_name_is_defined_twice():
    where = defaultdict(list)
    for module, path in _public_modules().items():
        for name in _defined(path) - _PROTOCOL:
            where[name].append(module)
    twice = {name: modules for name, modules in where.items() if len(modules) > 1}
    assert twice == {}, f"public names defined in more than one module: {twice}"


#: τ = k t / (2N) or its inverse written out: ``/ (2.0 * height)``, ``* 2 * height / k``.
_TIME_SCALE = re.compile(
    r"/\s*\(\s*2(\.0)?\s*\*\s*[\w.]*height\s*\)|\*\s*2(\.0)?\s*\*\s*[\w.]*height\s*/\s*[\w.]*k\b"
)


def _code_lines(path: Path) -> dict[int, str]:
    """The code of each line of ``path``, without strings (docstrings may state τ) and
    comments; a statement over several lines is joined onto its first."""
    lines: dict[int, str] = defaultdict(str)
    # f-strings are one STRING token before Python 3.12, FSTRING_MIDDLE parts after
    skip = (tokenize.STRING, tokenize.COMMENT, getattr(tokenize, "FSTRING_MIDDLE", -1))
    statement = 1
    for token in tokenize.generate_tokens(io.StringIO(path.read_text()).readline):
        if token.type in (tokenize.NEWLINE, tokenize.ENDMARKER):
            statement = token.end[0] + 1
        elif token.type not in skip and token.type != tokenize.NL:
            lines[statement] += token.string
    return lines


def test_the_time_scale_is_written_out_only_in_its_owner():
    copies = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.name == "timescale.py":
            continue
        for number, code in _code_lines(path).items():
            if _TIME_SCALE.search(code):
                copies.append(f"{path.relative_to(PACKAGE)}:{number}: {code.strip()}")
    assert copies == [], "τ ↔ steps written out outside kinsieve.timescale:\n" + "\n".join(copies)


def test_the_time_scale_check_finds_a_copy():
    assert _TIME_SCALE.search("tau = k * steps / (2.0 * height)")
    assert _TIME_SCALE.search("steps = tau * 2 * spec.height / k")
    assert not _TIME_SCALE.search("tau_of_steps(steps, k, height)")


CORE = PACKAGE.parents[1] / "rust" / "kinsieve-core" / "src"


def test_the_default_frequency_scale_is_written_once():
    """Every signature with a default k takes it from ``profiles.DEFAULT_K``: no function of
    the package gives ``k`` a number of its own as its default."""
    literal = []
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                continue
            arguments = node.args
            positional = [*arguments.posonlyargs, *arguments.args]
            pairs = list(
                zip(
                    positional[len(positional) - len(arguments.defaults) :],
                    arguments.defaults,
                    strict=True,
                )
            )
            pairs += [
                (a, d)
                for a, d in zip(arguments.kwonlyargs, arguments.kw_defaults, strict=True)
                if d is not None
            ]
            for argument, default in pairs:
                if argument.arg == "k" and isinstance(default, ast.Constant):
                    literal.append(f"{path.relative_to(PACKAGE)}:{node.lineno} {node.name}")
    # dataclass fields: ``k: float = 0.5`` at class level
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ClassDef):
                for item in node.body:
                    if (
                        isinstance(item, ast.AnnAssign)
                        and isinstance(item.target, ast.Name)
                        and item.target.id == "k"
                        and isinstance(item.value, ast.Constant)
                    ):
                        literal.append(f"{path.relative_to(PACKAGE)}:{item.lineno} {node.name}.k")
    assert literal == [], f"k defaults not taken from profiles.DEFAULT_K: {literal}"


def test_the_kernel_variable_is_read_in_one_place():
    """``KINSIEVE_KERNEL`` is read by ``Kernel::from_env`` alone; the rest of the core asks it."""
    read = re.compile(r"env::var(_os)?\s*\(\s*(KERNEL_VARIABLE|\"KINSIEVE_KERNEL\")")
    readers = [
        f"{path.relative_to(CORE)}:{number}"
        for path in sorted(CORE.rglob("*.rs"))
        for number, line in enumerate(path.read_text().splitlines(), 1)
        if read.search(line.split("//", 1)[0])
    ]
    assert len(readers) == 1, readers
    assert readers[0].startswith("kernel.rs:"), readers
