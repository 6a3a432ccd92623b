#!/usr/bin/env python3
"""Fails when the project's own includes form a loop, or when a layer includes one above it.

A unit is a header with the source file of the same name (core/include/rescueplan/core/grid.h and
core/src/grid.cpp are the unit core/grid). Unit A depends on unit B when a file of A includes B's
header. Two rules, both checked on every tracked C++ file:
  - no loop between units (A -> B -> ... -> A), which is what makes a change in one file need
    the other to be read first;
  - the layers point one way: core <- api <- server, client (core includes no api, server or
    client header; api no server or client header; server and client not each other's).
Prints every loop and every wrong-way include, and exits 1 if there is any. Run by
scripts/test.sh; usage: scripts/check_includes.py [REPO_ROOT]
"""
import os
import re
import subprocess
import sys

ROOT = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), '..')
os.chdir(ROOT)
# Tracked and untracked-but-not-ignored files, as they are in the working tree.
listed = subprocess.check_output(
    ['git', 'ls-files', '--cached', '--others', '--exclude-standard', '*.cpp', '*.h'], text=True)
files = sorted(f for f in set(listed.split()) if os.path.isfile(f))
present = set(files)
INCLUDE_ROOTS = {  # include prefix -> folder holding it
    'rescueplan/core/': 'core/include/rescueplan/core/',
    'rescueplan/api/': 'api/include/rescueplan/api/',
    'rescueplan/server/': 'server/include/rescueplan/server/',
    'rescueplan/client/': 'client/include/rescueplan/client/',
}
LAYER_RANK = {'core': 0, 'api': 1, 'server': 2, 'client': 2}


def layer(path):
    top = path.split('/', 1)[0]
    return top if top in LAYER_RANK else None


def unit(path):
    """core/include/rescueplan/core/x.h and core/src/x.cpp -> core/x."""
    stem = os.path.splitext(path)[0]
    for folder in INCLUDE_ROOTS.values():
        if stem.startswith(folder):
            return folder.split('/', 1)[0] + '/' + stem[len(folder):]
    for lay in LAYER_RANK:
        if stem.startswith(lay + '/src/'):
            return lay + '/' + stem[len(lay + '/src/'):]
    return stem


def resolve(includer, name):
    for prefix, folder in INCLUDE_ROOTS.items():
        if name.startswith(prefix):
            path = folder + name[len(prefix):]
            return path if path in present else None
    local = os.path.normpath(os.path.join(os.path.dirname(includer), name))
    return local if local in present else None


INCLUDE = re.compile(r'^\s*#\s*include\s*"([^"]+)"', re.M)
edges = {}
wrong_way = []
for f in files:
    with open(f, encoding='utf-8') as fh:
        text = fh.read()
    for name in INCLUDE.findall(text):
        target = resolve(f, name)
        if target is None:
            continue
        a, b = unit(f), unit(target)
        if a != b:
            edges.setdefault(a, set()).add(b)
        la, lb = layer(f), layer(target)
        if la and lb and la != lb and LAYER_RANK[lb] >= LAYER_RANK[la]:
            wrong_way.append(f'{f} includes {name} ({la} may not include {lb})')

# Tarjan's strongly connected components: every component of more than one unit is a loop.
index, low, on_stack, stack, loops = {}, {}, set(), [], []
counter = [0]


def visit(v):
    index[v] = low[v] = counter[0]
    counter[0] += 1
    stack.append(v)
    on_stack.add(v)
    for w in sorted(edges.get(v, ())):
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
            loops.append(sorted(component))


sys.setrecursionlimit(10000)
for v in sorted(edges):
    if v not in index:
        visit(v)
for loop in loops:
    print('include loop: ' + ' <-> '.join(loop))
for line in wrong_way:
    print('wrong-way include: ' + line)
if loops or wrong_way:
    sys.exit(1)
print(f'includes: {len(files)} files, no loop, layers point one way')
