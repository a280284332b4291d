#!/usr/bin/env python3
"""Import circles between the modules of the host crates.

Usage: python3 tools/module_cycles.py [CRATE_DIR...]   (from the repository root; default:
the four precompute crates). Exits 1 if a crate's library code has a circle.

Reads every `.rs` file under each crate's `src/`, resolves the `crate::`, `super::` and
`self::` paths it names (in `use` trees and inline paths; comments and strings left out) to
the deepest module that exists, and reduces each reference to the two sibling modules under
their common parent: `stability::cases` naming `crate::stability::host::HostSection` is the
edge cases -> host. A module naming its own parent or child is no edge (`use super::*` in a
child is how Rust modules are written). Prints each crate's strongly connected groups: first
those of the library code, then the further ones its test code adds (`#[cfg(test)]` modules,
`tests.rs` files), which are listed but do not fail the check. Grep-level parsing: macros,
raw strings and `#[path]` modules are not understood.
"""
import os
import re
import sys

CRATES = ["precompute/fem", "precompute/learn", "precompute/eval", "precompute/cli"]
VISIBILITY = r"(pub(\([^)]*\))?\s+)?"


def modules_of(src):
    """File path -> module path (a tuple), for every .rs file under `src`."""
    out = {}
    for root, _, files in os.walk(src):
        for f in files:
            if not f.endswith(".rs"):
                continue
            path = os.path.join(root, f)
            rel = os.path.relpath(path, src)[:-3].split(os.sep)
            if rel in (["lib"], ["main"]):
                out[path] = ()
            elif rel[-1] == "mod":
                out[path] = tuple(rel[:-1])
            else:
                out[path] = tuple(rel)
    return out


def code(line):
    """`line` without its string and char literals and its comment."""
    line = re.sub(r'"(\\.|[^"\\])*"', '""', line)
    line = re.sub(r"'(\\.|[^'\\])'", "''", line)
    return line.split("//")[0]


def expand(tree):
    """A use tree as paths: `a::{b, c::{d, self}}` -> ['a::b', 'a::c::d', 'a::c']."""
    tree = re.sub(r"\s+as\s+\w+", "", tree)
    tree = re.sub(r"\s+", "", tree)
    start = tree.find("{")
    if start < 0:
        return [tree]
    depth = 0
    for i in range(start, len(tree)):
        depth += (tree[i] == "{") - (tree[i] == "}")
        if depth == 0:
            break
    head, inner = tree[:start], tree[start + 1 : i]
    parts, depth, cur = [], 0, ""
    for c in inner + ",":
        if c == "," and depth == 0:
            parts.append(cur)
            cur = ""
            continue
        depth += (c == "{") - (c == "}")
        cur += c
    out = []
    for p in filter(None, parts):
        for e in expand(p):
            out.append(head.rstrip(":") if e == "self" else head + e)
    return out


def references(path, mod):
    """(line, module path named, whether in test code) for each path the file names."""
    inline = []  # (name, brace depth it closes at, test code)
    depth, pending, cfg_test = 0, "", False
    with open(path, encoding="utf-8") as f:
        lines = f.read().splitlines()
    for no, raw in enumerate(lines, 1):
        line = code(raw)
        here = mod + tuple(n for n, _, _ in inline)
        test = "tests" in mod or any(t for _, _, t in inline)
        paths = []
        if pending or re.match(r"\s*" + VISIBILITY + r"use\s", line):
            pending += " " + line
            if ";" in line:
                tree = re.sub(r"^\s*" + VISIBILITY + r"use\s+", "", pending.strip())
                paths = expand(tree.rstrip(";").strip())
                pending = ""
        else:
            paths = re.findall(r"\b((?:crate|super|self)(?:::\w+)+)", line)
        for p in paths:
            parts = p.split("::")
            if parts[0] == "crate":
                yield no, tuple(parts[1:]), test
            elif parts[0] in ("super", "self"):
                base = list(here)
                while parts and parts[0] in ("super", "self"):
                    if parts[0] == "super":
                        base = base[:-1]
                    parts = parts[1:]
                yield no, tuple(base + parts), test
        m = re.match(r"\s*" + VISIBILITY + r"mod\s+(\w+)\s*\{", line)
        if m:
            inline.append((m.group(3), depth, cfg_test or test))
        depth += line.count("{") - line.count("}")
        while inline and depth <= inline[-1][1]:
            inline.pop()
        if line.strip():
            cfg_test = line.strip() == "#[cfg(test)]"


def graph(files, with_tests):
    """Sibling edges a -> b, each with the first place that makes it."""
    known = set(files.values())
    edges, why = {}, {}
    for path, mod in sorted(files.items()):
        for no, ref, test in references(path, mod):
            if test and not with_tests:
                continue
            target = next(ref[:k] for k in range(len(ref), -1, -1) if ref[:k] in known)
            k = 0
            while k < min(len(mod), len(target)) and mod[k] == target[k]:
                k += 1
            if k == len(mod) or k == len(target):
                continue  # the module itself, an ancestor or a descendant
            a, b = mod[: k + 1], target[: k + 1]
            edges.setdefault(a, set()).add(b)
            why.setdefault((a, b), f"{path}:{no}")
    return edges, why


def circles(edges):
    """The strongly connected groups of more than one module (Tarjan)."""
    nodes = sorted(set(edges) | {b for out in edges.values() for b in out})
    index, low, stack, on, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                found.append(sorted(group))

    for v in nodes:
        if v not in index:
            visit(v)
    return found


def name(m):
    return "::".join(m) or "crate"


def main():
    failed = False
    for crate in sys.argv[1:] or CRATES:
        files = modules_of(os.path.join(crate, "src"))
        edges, why = graph(files, with_tests=False)
        library = circles(edges)
        count = sum(len(out) for out in edges.values())
        print(f"{crate}: {count} sibling imports, {len(library)} circle(s)")
        failed |= bool(library)
        test_edges, test_why = graph(files, with_tests=True)
        tests = [c for c in circles(test_edges) if c not in library]
        for label, groups, e, w in (("circle", library, edges, why),
                                    ("circle through test code", tests, test_edges, test_why)):
            for group in groups:
                print(f"  {label}: " + " <-> ".join(name(m) for m in group))
                for a in group:
                    for b in sorted(e.get(a, ())):
                        if b in group:
                            print(f"    {name(a)} -> {name(b)}  ({w[(a, b)]})")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
