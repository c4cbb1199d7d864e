"""The floors of the architecture: every module imports only from its own floor or below, no
import of the project hides inside a function, and no two modules import each other (directly or
in a ring). Imports under `if TYPE_CHECKING:` count like any other: an annotation that needs a
module above, or one that closes a ring, is the same coupling.

Floors (docs/architecture.md): 0 scene; 1 mpsfdm.shared, the contract (keyed numba cache, Dataset
schema, lattice, time loop); 2 the solvers fdm, mps; 3 compare; 4 studies; 5 report; 6 the command
line and the bench (the mpsfdm package's own modules). Every package sits on one floor."""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("scene", "mpsfdm", "mpsfdm/shared", "fdm", "mps", "compare", "studies", "report")
FLOORS = {"scene": 0, "mpsfdm.shared": 1, "fdm": 2, "mps": 2, "compare": 3, "studies": 4, "report": 5, "mpsfdm": 6}


def floor(module: str) -> int:
    """The floor of a dotted module name: its own entry, else its package's."""
    parts = module.split(".")
    for k in range(len(parts), 0, -1):
        if ".".join(parts[:k]) in FLOORS:
            return FLOORS[".".join(parts[:k])]
    raise KeyError(module)


def modules():
    """{dotted name: path} of every project module outside tests."""
    out = {}
    for folder in PACKAGES:
        pkg = folder.replace("/", ".")
        for path in sorted((ROOT / folder).glob("*.py")):
            name = pkg if path.stem == "__init__" else f"{pkg}.{path.stem}"
            out[name] = path
    return out


def project_imports(name: str, path: Path):
    """[(imported module, line, inside a function)] of the project modules `name` imports."""
    tree = ast.parse(path.read_text())
    package = name if path.stem == "__init__" else name.rsplit(".", 1)[0]
    functions = {id(n) for f in ast.walk(tree) if isinstance(f, (ast.FunctionDef, ast.AsyncFunctionDef))
                 for n in ast.walk(f)}
    out = []
    for node in ast.walk(tree):
        targets = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                stem = ".".join(base + ([node.module] if node.module else []))
            else:
                stem = node.module
            # "from pkg import sub" names a submodule when one exists
            targets = [f"{stem}.{a.name}" for a in node.names]
        for t in targets:
            if t.split(".")[0] in PACKAGES:
                out.append((_resolve(t), node.lineno, id(node) in functions))
    return out


def _resolve(dotted: str) -> str:
    """The longest prefix of an imported name that is a project module (pkg.mod.func -> pkg.mod)."""
    parts = dotted.split(".")
    for k in range(len(parts), 0, -1):
        if ".".join(parts[:k]) in MODULES:
            return ".".join(parts[:k])
    return parts[0]


MODULES = modules()


def test_no_module_imports_from_a_higher_floor_or_inside_a_function():
    """Every import of a project module is at module level and from the module's floor or below."""
    bad = []
    for name, path in MODULES.items():
        for target, line, in_function in project_imports(name, path):
            if in_function:
                bad.append(f"{path.relative_to(ROOT)}:{line} imports {target} inside a function")
            elif floor(target) > floor(name):
                bad.append(f"{path.relative_to(ROOT)}:{line} ({name}, floor {floor(name)}) imports {target} "
                           f"(floor {floor(target)})")
    assert not bad, "\n".join(bad)


def test_tests_import_the_project_at_module_level():
    """A test module's project imports sit at its top too, so a test file names what it exercises
    before its first test (optional third-party packages, such as obspy, may still load on use)."""
    bad = [f"{path.relative_to(ROOT)}:{line} imports {target} inside a function"
           for path in sorted((ROOT / "tests").rglob("*.py"))
           for target, line, in_function in project_imports("tests." + path.stem, path) if in_function]
    assert not bad, "\n".join(bad)


def test_no_import_cycles():
    """The module import graph (module-level imports) has no cycle."""
    graph = {name: {t for t, _, f in project_imports(name, path) if not f and t != name and t in MODULES}
             for name, path in MODULES.items()}
    state, cycle = {}, []

    def visit(n, stack):
        state[n] = "open"
        for m in sorted(graph[n]):
            if m.startswith(n + ".") or n.startswith(m + "."):
                continue  # a package and its own submodules
            if state.get(m) == "open":
                cycle.append(stack[stack.index(m):] + [m] if m in stack else [n, m])
            elif m not in state:
                visit(m, stack + [m])
        state[n] = "done"

    for n in sorted(graph):
        if n not in state:
            visit(n, [n])
    assert not cycle, cycle


def test_the_floor_table_is_complete():
    """Every project module has a floor (a new package must be placed in the table), and the table
    gives floors to whole packages only, so every package sits on one floor."""
    assert set(FLOORS) == {folder.replace("/", ".") for folder in PACKAGES}
    for name in MODULES:
        floor(name)


def _unannotated(path: Path) -> list[str]:
    """Public functions and methods of a module with an argument or return type missing."""
    out = []

    def visit(body, owner=""):
        for node in body:
            if isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
                visit(node.body, node.name + ".")
            elif isinstance(node, ast.FunctionDef) and (not node.name.startswith("_") or node.name == "__init__"):
                a = node.args
                missing = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs
                           if x.annotation is None and x.arg not in ("self", "cls")]
                missing += ["*" + x.arg for x in (a.vararg, a.kwarg) if x is not None and x.annotation is None]
                if node.returns is None and node.name != "__init__":
                    missing.append("return")
                if missing:
                    out.append(f"{path.relative_to(ROOT)}:{node.lineno} {owner}{node.name}: {', '.join(missing)}")

    visit(ast.parse(path.read_text()).body)
    return out


def test_public_functions_have_type_hints():
    """Every public function and method outside the kernel and twin modules (the underscore
    modules: numba kernels and their numpy twins, array functions by design) annotates every
    argument and its return."""
    bad = [line for name, path in MODULES.items() if not path.stem.startswith("_") or path.stem in ("__init__", "__main__")
           for line in _unannotated(path)]
    assert not bad, "\n".join(bad)


def test_modules_stay_short_or_say_why():
    """No module is over 300 lines unless its docstring states why ("Over 300 lines: ...")."""
    long = []
    for path in MODULES.values():
        text = path.read_text()
        n = len(text.splitlines())
        if n > 300 and "Over 300 lines:" not in (ast.get_docstring(ast.parse(text)) or ""):
            long.append(f"{path.relative_to(ROOT)} ({n} lines)")
    assert not long, long
