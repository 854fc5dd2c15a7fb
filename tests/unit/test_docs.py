"""The documents a newcomer reads are true: every Python block of the getting-started page runs,
and the README keeps its size and the blocks CI reads."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_getting_started_blocks_run(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # blocks that write files write them here
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "getting-started.md").read_text(), re.S)
    assert len(blocks) >= 3
    namespace = {}
    for i, block in enumerate(blocks):
        exec(compile(block, f"getting-started.md block {i + 1}", "exec"), namespace)


def test_readme_is_short_and_keeps_the_ci_blocks():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 200
    for marker in ("<!-- main-command -->", "<!-- test-command -->"):
        assert re.search(re.escape(marker) + r"\n```bash\n.+\n```", text), marker


def _project_imports(module_level: bool):
    """{module: path} of the project's modules, and (module, imported name, line) for each name
        an import statement of theirs names (``module_level``: only the statements at module level,
        which run on import; else every one, those inside functions too).  ``from pkg import sub``
        names ``pkg.sub`` only, ``from pkg.mod import name`` both ``pkg.mod`` and ``pkg.mod.name``;
    the caller resolves a name to the module that holds it."""
    import ast

    modules = {}
    for pkg in ("materials", "integrators", "cslbench"):
        for path in (ROOT / pkg).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            modules[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    found = []
    for m, path in modules.items():
        base = m if path.name == "__init__.py" else m.rpartition(".")[0]
        tree = ast.parse(path.read_text())
        for node in tree.body if module_level else ast.walk(tree):
            if isinstance(node, ast.Import):
                found += [(m, a.name, node.lineno) for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                mod = node.module
                if node.level:
                    up = base.split(".")
                    mod = ".".join(up[: len(up) - node.level + 1] + ([node.module] if node.module else []))
                subs = [f"{mod}.{a.name}" for a in node.names]
                found += [(m, t, node.lineno) for t in ([] if node.module is None else [mod]) + subs]
    return modules, found


def _assert_acyclic(edges: dict, where: dict, what: str) -> None:
    """Depth-first search of ``edges`` {node: {node}}; a cycle fails naming each edge's import."""
    state, stack = {}, []

    def visit(p):
        state[p] = "open"
        stack.append(p)
        for q in sorted(edges.get(p, ())):
            if state.get(q) == "open":
                loop = stack[stack.index(q) :] + [q]
                hops = " -> ".join(f"{a} ({where[(a, b)]})" for a, b in zip(loop, loop[1:]))
                raise AssertionError(f"{what} cycle: {hops} -> {q}")
            if q not in state:
                visit(q)
        stack.pop()
        state[p] = "done"

    for p in sorted(edges):
        if p not in state:
            visit(p)


def test_no_import_cycle():
    """The project's modules import each other without a cycle (module-level imports: a lazy
    import runs after both modules exist).  A package's ``__init__`` importing its own
    submodules is not a cycle unless a submodule imports it back."""
    modules, found = _project_imports(module_level=True)
    edges, where = {}, {}
    for m, t, line in found:
        if t in modules and t != m:
            edges.setdefault(m, set()).add(t)
            where.setdefault((m, t), f"line {line}")
    _assert_acyclic(edges, where, "import")


def test_no_package_cycle():
    """The packages form layers: no package reaches back to one that imports it, counting
    every import, those inside functions too (a lazy import hides a tangle, it does not undo
    it).  A package importing its own subpackages is not an edge; the root package's modules
    (``cslbench.registry``) are beneath every subpackage that imports them."""
    modules, found = _project_imports(module_level=False)
    packages = {m for m, path in modules.items() if path.name == "__init__.py"}
    edges, where = {}, {}
    for m, t, line in found:
        while t and t not in modules:
            t = t.rpartition(".")[0]
        if not t:
            continue
        a, b = (x if x in packages else x.rpartition(".")[0] for x in (m, t))
        if a != b and not b.startswith(a + "."):
            edges.setdefault(a, set()).add(b)
            where.setdefault((a, b), f"{m}:{line}")
    _assert_acyclic(edges, where, "package")


def test_dotted_references_resolve():
    """Every ``cslbench.x.y`` / ``materials.x`` / ``integrators.x`` a docstring, comment or page
    names is a module or an attribute that exists (a renamed module leaves none behind)."""
    import importlib
    import tokenize

    pattern = re.compile(r"(?<![\w.])((?:cslbench|materials|integrators)(?:\.[A-Za-z_]\w*)+)")
    groups = {"cslbench.laws", "cslbench.integrators", "cslbench.specimens", "cslbench.quantities", "cslbench.shapes"}

    def resolves(name):
        parts = name.split(".")
        for i in range(len(parts), 0, -1):
            try:
                obj = importlib.import_module(".".join(parts[:i]))
            except ImportError:
                continue
            try:
                for attr in parts[i:]:
                    obj = getattr(obj, attr)
                return True
            except AttributeError:
                return False
        return False

    files = [ROOT / "README.md", *(ROOT / "docs").glob("*.md")]
    for pkg in ("materials", "integrators", "cslbench", "examples", "benchmarks"):
        files += list((ROOT / pkg).rglob("*.py"))

    def prose(path):  # a page, or a module's strings and comments (its code is checked by running it)
        if path.suffix == ".md":
            return path.read_text()
        with path.open("rb") as f:
            kinds = (tokenize.STRING, tokenize.COMMENT)
            return "\n".join(t.string for t in tokenize.tokenize(f.readline) if t.type in kinds)

    stale = {}
    for path in files:
        for m in pattern.finditer(prose(path)):
            name = m.group(1)
            if name in groups or name.endswith((".py", ".md", ".toml", ".json")):
                continue
            if not resolves(name):
                stale.setdefault(name, str(path.relative_to(ROOT)))
    assert not stale, stale


def test_product_functions_and_modules_are_short():
    """Issue 29: no function of the product packages longer than 120 lines, no module longer
    than 600 (a longer one is two concepts, or a loop that wants its pieces named)."""
    import ast

    root = ROOT
    long = []
    for package in ("cslbench", "materials", "integrators"):
        for path in sorted((root / package).rglob("*.py")):
            text = path.read_text()
            if text.count("\n") > 600:
                long.append(f"{path.relative_to(root)}: {text.count(chr(10))} lines")
            for node in ast.walk(ast.parse(text)):
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    n = node.end_lineno - node.lineno + 1
                    if n > 120:
                        long.append(f"{path.relative_to(root)}:{node.lineno} {node.name}: {n} lines")
    assert not long, long
