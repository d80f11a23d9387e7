"""The house: every runtime module in its layer, each layer importing only the ones below it, no import
cycle, no module much over 400 lines. The checker is tried on the runtime's own import graph and on that
graph with a cycle and with a layer breach added, which it must report."""
import ast
import pathlib

ROOT = pathlib.Path(__file__).resolve().parent.parent
RUNTIME = ROOT / "bounding"
MAX_LINES = 420  # "about 400"

# Layer of each package, lowest first. The two models share a rank and may not import each other.
LAYERS = {
    "generated": 0,
    "bounding": 1, "bounding.parameters": 1, "bounding.results": 1,  # the shared vocabulary
    "bounding.units": 1.5,  # the results' units and tables (it names the parameters)
    "bounding.numerics": 2,
    "bounding.flexible": 3, "bounding.gait": 3,
    "bounding.studies": 4,
    "bounding.cli": 5,
    "bounding.api": 6,
}


def module_name(path: pathlib.Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules() -> dict:
    """Every runtime module: name -> path."""
    return {module_name(p): p for p in sorted(RUNTIME.rglob("*.py"))}


def imports_of(name: str, path: pathlib.Path, known: set) -> set:
    """The runtime and generated/ modules NAME imports anywhere in its source (module level, in functions,
    under TYPE_CHECKING): `from a.b import c` counts as a.b.c where that is a module, else a.b."""
    out = set()
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[:len(package.split(".")) - node.level + 1] + ([base] if base
                                                                                                 else []))
            for a in node.names:
                out.add(f"{base}.{a.name}" if f"{base}.{a.name}" in known else base)
    return {m for m in out if m.split(".")[0] in ("bounding", "generated") and m != name}


def graph() -> dict:
    mods = modules()
    known = set(mods) | {module_name(p) for p in (ROOT / "generated").rglob("*.py")}
    return {name: imports_of(name, path, known) for name, path in mods.items()}


def layer_of(name: str) -> tuple:
    """(rank, package) of a module: its longest prefix in LAYERS."""
    parts = name.split(".")
    for k in range(len(parts), 0, -1):
        prefix = ".".join(parts[:k])
        if prefix in LAYERS:
            return LAYERS[prefix], prefix
    raise KeyError(f"{name} is in no layer: add its package to LAYERS")


def breaches(g: dict) -> list:
    """Imports that reach a layer not below the importer's (other than its own package)."""
    out = []
    for a, targets in g.items():
        rank, package = layer_of(a)
        for b in targets:
            rank_b, package_b = layer_of(b)
            if package_b != package and rank_b >= rank:
                out.append(f"{a} -> {b}")
    return sorted(out)


def cycles(g: dict) -> list:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in g.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(g):
        if v not in index:
            visit(v)
    return sorted(out)


def test_every_runtime_module_is_in_a_layer_package():
    names = modules()
    assert {"bounding.numerics.newton", "bounding.flexible.orbit", "bounding.gait.solve",
            "bounding.studies.atlas", "bounding.cli.main"} <= set(names)
    top_level = sorted(n for n in names if n.count(".") == 1 and not (RUNTIME / n.split(".")[1]).is_dir())
    assert top_level == ["bounding.api", "bounding.parameters", "bounding.results", "bounding.units"]
    for name in names:
        layer_of(name)


def test_no_import_cycle_and_no_layer_breach():
    g = graph()
    assert sum(len(t) for t in g.values()) > 100  # the graph is read, not empty
    assert cycles(g) == []
    assert breaches(g) == []


def test_the_checker_reports_a_cycle_and_a_breach_added_to_the_runtime():
    g = graph()
    assert "bounding.numerics.budget" in g["bounding.numerics.newton"]
    with_cycle = {**g, "bounding.numerics.budget": g["bounding.numerics.budget"] | {"bounding.numerics.newton"}}
    assert cycles(with_cycle) == [["bounding.numerics.budget", "bounding.numerics.newton"]]
    assert breaches(with_cycle) == []
    with_breach = {**g, "bounding.numerics.hybrid": g["bounding.numerics.hybrid"] | {"bounding.gait.model"}}
    assert breaches(with_breach) == ["bounding.numerics.hybrid -> bounding.gait.model"]
    across_models = {**g, "bounding.gait.model": g["bounding.gait.model"] | {"bounding.flexible.approx"}}
    assert breaches(across_models) == ["bounding.gait.model -> bounding.flexible.approx"]


def test_a_lazy_import_in_a_function_is_an_import(tmp_path):
    src = tmp_path / "m.py"
    src.write_text("def f():\n    from bounding.cli.main import main\n    import bounding.studies.atlas\n")
    assert imports_of("bounding.numerics.m", src, {"bounding.cli.main"}) == {"bounding.cli.main",
                                                                             "bounding.studies.atlas"}


def test_no_module_is_much_over_400_lines():
    lengths = {name: len(path.read_text().splitlines()) for name, path in modules().items()}
    assert {name: n for name, n in lengths.items() if n > MAX_LINES} == {}
