#!/usr/bin/env python3
"""Fail on an import cycle between the top-level modules of any crate of the workspace.

A top-level module is a file `src/<m>.rs` or a folder `src/<m>/`; module `a` depends on `b` when
a file of `a` names `crate::b` (in a path or a `use crate::{b, ...}` group), outside comments and
the `#[cfg(test)]` part of a file. Prints each cycle (a strongly connected component of more than
one module) and exits 1 if there is one. Run: `python3 .ci/module_cycles.py` (from anywhere).
"""
import os
import re
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")


def modules(src):
    out = {}
    for entry in os.listdir(src):
        path = os.path.join(src, entry)
        if entry.endswith(".rs") and entry not in ("lib.rs", "main.rs"):
            out.setdefault(entry[:-3], []).append(path)
        elif os.path.isdir(path):
            for root, _, files in os.walk(path):
                out.setdefault(entry, []).extend(
                    os.path.join(root, f) for f in files if f.endswith(".rs"))
    return out


def depends(mods):
    graph = {m: set() for m in mods}
    path = re.compile(r"\bcrate::([a-z_][a-z0-9_]*)")
    group = re.compile(r"\buse\s+crate::\{(.*?)\};", re.S)
    for m, files in mods.items():
        for f in files:
            text = open(f, encoding="utf-8").read()
            cut = text.find("#[cfg(test)]")
            text = text if cut < 0 else text[:cut]
            text = re.sub(r"//[^\n]*", "", text)
            names = set(path.findall(text))
            for g in group.findall(text):
                names.update(re.findall(r"(?:^|[,{\s])([a-z_][a-z0-9_]*)\s*(?=::|,|$|\})", g))
            graph[m].update(n for n in names if n in mods and n != m)
    return graph


def cycles(graph):
    """Tarjan's strongly connected components, iteratively."""
    index, low, stack, on, comps, counter = {}, {}, [], set(), [], [0]
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        x = stack.pop()
                        on.discard(x)
                        comp.append(x)
                        if x == v:
                            break
                    if len(comp) > 1:
                        comps.append(sorted(comp))
            elif w not in index:
                index[w] = low[w] = counter[0]
                counter[0] += 1
                stack.append(w)
                on.add(w)
                work.append((w, iter(sorted(graph[w]))))
            elif w in on:
                low[v] = min(low[v], index[w])
    return comps


def main():
    srcs = [os.path.join(ROOT, "src")]
    crates = os.path.join(ROOT, "crates")
    srcs += [os.path.join(crates, c, "src") for c in sorted(os.listdir(crates))]
    bad = 0
    for src in srcs:
        if not os.path.isdir(src):
            continue
        for comp in cycles(depends(modules(src))):
            bad += 1
            print(f"module cycle in {os.path.relpath(src, ROOT)}: {' <-> '.join(comp)}")
    print(f"{bad} module cycle(s)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
