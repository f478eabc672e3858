#!/usr/bin/env python3
"""Checks that the host's layers only point down: every `crate::LAYER` a file names is its
own layer or one listed before it. Run from the repository root; exits 1 on a violation."""
import pathlib, re, sys

ORDER = ["error", "engine", "setup", "protocol", "io", "config", "analysis", "figures",
         "sweep", "cli"]
root = pathlib.Path("host/src")
bad = []
for path in sorted(root.rglob("*.rs")):
    rel = path.relative_to(root)
    layer = rel.parts[0].removesuffix(".rs")
    if layer in ("lib", "main"):
        continue
    if layer not in ORDER:
        bad.append(f"{rel}: not in a known layer")
        continue
    text = path.read_text()
    for m in re.finditer(r"\bcrate::([a-z_]+)", text):
        used = m.group(1)
        if used in ORDER and ORDER.index(used) > ORDER.index(layer):
            line = text.count("\n", 0, m.start()) + 1
            bad.append(f"{rel}:{line}: {layer} uses {used}, a layer above it")

# Module-level cycles: an edge from each file's module to every module it names.
modules = {}
for path in sorted(root.rglob("*.rs")):
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "mod":
        parts = parts[:-1]
    if parts in (["lib"], ["main"]):
        continue
    modules["::".join(parts)] = path
edges = {m: set() for m in modules}
for m, path in modules.items():
    for ref in re.finditer(r"\bcrate::((?:[a-z_]+::)*[a-z_]+)", path.read_text()):
        segs = ref.group(1).split("::")
        for k in range(len(segs), 0, -1):
            target = "::".join(segs[:k])
            if target in modules:
                if target != m:
                    edges[m].add(target)
                break
state = {}
def visit(m, stack):
    state[m] = 1
    stack.append(m)
    for n in sorted(edges[m]):
        if state.get(n) == 1:
            bad.append("cycle: " + " -> ".join(stack[stack.index(n):] + [n]))
        elif n not in state:
            visit(n, stack)
    stack.pop()
    state[m] = 2
for m in sorted(modules):
    if m not in state:
        visit(m, [])
for b in bad:
    print(b)
print(f"{'FAIL' if bad else 'ok'}: layers {' < '.join(ORDER)}; {len(modules)} modules, no import cycle" if not bad else "FAIL")
sys.exit(1 if bad else 0)
