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


def test_no_import_cycle():
    """The project's modules import each other without a cycle (module-level imports)."""
    import ast

    packages = ("materials", "integrators", "cslbench")
    graph = {}
    for pkg in packages:
        for path in (ROOT / pkg).rglob("*.py"):
            mod = ".".join(path.relative_to(ROOT).with_suffix("").parts)
            is_pkg = mod.endswith(".__init__")
            mod = mod.removesuffix(".__init__")
            deps = set()
            for node in ast.parse(path.read_text()).body:  # module level only: lazy imports are not cycles
                if isinstance(node, ast.Import):
                    deps |= {a.name for a in node.names}
                elif isinstance(node, ast.ImportFrom):
                    base = mod if is_pkg else mod.rpartition(".")[0]
                    for _ in range(node.level - 1):
                        base = base.rpartition(".")[0]
                    target = (f"{base}.{node.module}" if node.module else base) if node.level else node.module
                    # `from pkg import sub` depends on the submodule; `from pkg.mod import name` on the module
                    subs = {f"{target}.{a.name}" for a in node.names}
                    deps |= subs if node.module is None else {target} | subs
            graph[mod] = {d for d in deps if d.split(".")[0] in packages}
    graph = {m: {d for d in deps if d in graph and d != m} for m, deps in graph.items()}
    # a package's __init__ importing its own submodules is not a cycle unless a submodule imports it back
    state, stack = {}, []

    def visit(m):
        state[m] = "open"
        stack.append(m)
        for d in sorted(graph[m]):
            if state.get(d) == "open":
                raise AssertionError("import cycle: " + " -> ".join(stack[stack.index(d) :] + [d]))
            if d not in state:
                visit(d)
        stack.pop()
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m)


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
