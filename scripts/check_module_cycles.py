"""Fail when the top-level modules of a crate import each other in a circle.

Within each library crate (crates/*/src), module `a` depends on module `b`
when its code (not its comments or docs, not its test modules) names
`crate::b`. The dependencies must form no cycle, so that each crate reads
one way, as the crates do (model < mpc < sim < py, which Cargo enforces).
Run by scripts/test.sh.
"""

import collections
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def code_of(path: pathlib.Path) -> str:
    """The file's text without comments and without what follows its first
    `#[cfg(test)]` (test modules may use anything)."""
    text = re.sub(r"//[^\n]*", "", path.read_text(encoding="utf-8"))
    return text.split("#[cfg(test)]")[0]


def dependencies(src: pathlib.Path) -> dict:
    modules = collections.defaultdict(list)
    for path in sorted(src.rglob("*.rs")):
        parts = path.relative_to(src).parts
        if parts in (("lib.rs",), ("main.rs",)):
            continue
        modules[parts[0].removesuffix(".rs")].append(path)
    graph = {m: set() for m in modules}
    for m, paths in modules.items():
        for path in paths:
            code = code_of(path)
            names = set(re.findall(r"crate::(\w+)", code))
            for group in re.findall(r"crate::\{([^}]*)\}", code):
                names.update(re.findall(r"\b(\w+)\b", group))
            graph[m].update(n for n in names if n in modules and n != m)
    return graph


def cycles(graph: dict) -> list:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def main() -> int:
    bad = []
    for src in sorted(ROOT.glob("crates/*/src")):
        graph = dependencies(src)
        for component in cycles(graph):
            edges = "; ".join(f"{a} -> {', '.join(sorted(graph[a] & set(component)))}" for a in component)
            bad.append(f"{src.parent.name}: modules {', '.join(component)} import each other ({edges})")
    for line in bad:
        print(line, file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
