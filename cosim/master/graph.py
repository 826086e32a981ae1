"""The connection graph: stepping order and algebraic loops.

Nodes are variables ``(component, variable)``. Edges run from a connected
output to the input it feeds, and, inside a component, from an input to every
output that depends on it directly (``Variable.depends_on``; ``None`` means
"every input", the FMI default). A cycle in this graph is an algebraic loop.
"""

from __future__ import annotations

from typing import Hashable, Iterable, Mapping, Sequence


def strongly_connected(nodes: Sequence[Hashable],
                       edges: Mapping[Hashable, Iterable[Hashable]]) -> list[list]:
    """Tarjan's strongly connected components, iterative (no recursion limit)."""
    index: dict = {}
    low: dict = {}
    on_stack: set = set()
    stack: list = []
    result: list[list] = []
    counter = 0
    for root in nodes:
        if root in index:
            continue
        work = [(root, iter(edges.get(root, ())))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, it = work[-1]
            advanced = False
            for nxt in it:
                if nxt not in index:
                    index[nxt] = low[nxt] = counter
                    counter += 1
                    stack.append(nxt)
                    on_stack.add(nxt)
                    work.append((nxt, iter(edges.get(nxt, ()))))
                    advanced = True
                    break
                if nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
            if advanced:
                continue
            work.pop()
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
            if low[node] == index[node]:
                comp = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    comp.append(w)
                    if w == node:
                        break
                result.append(comp[::-1])
    return result


def algebraic_loops(nodes: Sequence[Hashable],
                    edges: Mapping[Hashable, Iterable[Hashable]]) -> list[list]:
    """Cycles of direct feed-through: SCCs with more than one node or a self-loop."""
    loops = []
    for comp in strongly_connected(nodes, edges):
        if len(comp) > 1 or comp[0] in set(edges.get(comp[0], ())):
            loops.append(comp)
    return loops


def topological_order(nodes: Sequence[Hashable],
                      edges: Mapping[Hashable, Iterable[Hashable]]) -> list:
    """Kahn's algorithm; ties and cycles are broken by the order of ``nodes``.

    When every remaining node has a predecessor (a feedback cycle), the first
    remaining node in ``nodes`` goes next, so the order is total and
    deterministic.
    """
    rank = {n: i for i, n in enumerate(nodes)}
    indeg = {n: 0 for n in nodes}
    for a in nodes:
        for b in set(edges.get(a, ())):
            if b != a:
                indeg[b] += 1
    remaining = list(nodes)
    order = []
    while remaining:
        ready = [n for n in remaining if indeg[n] == 0]
        nxt = min(ready, key=rank.__getitem__) if ready else remaining[0]
        order.append(nxt)
        remaining.remove(nxt)
        for b in set(edges.get(nxt, ())):
            if b != nxt and b in indeg and b in remaining:
                indeg[b] -= 1
    return order
