"""Find what holds each part of a model: supports, bonds, or only contact and springs.

Parts are the bodies of the model (`ElementBlock.part`, or the block's name when it has
none); parts that share nodes are one body. A body is *held* when a chain of permanent
links (shared nodes, ties, rigid connectors, springs that pull and push) joins it to
boundary conditions along all three axes; *conditionally held* when the chain needs contact
or a spring that acts one way only (tension-only, compression-only), which carry no
stiffness until they engage, so that a static solve is singular until then (a body
supported along some axes only counts here too); and *free* when nothing joins it to a
support at all.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vsurgery.fe.model import FEModel, SpringSet


@dataclass(frozen=True)
class Holding:
    """Bodies of a model by how they are held: `conditional` and `free` list body names
    (a body's name joins its parts' names with '+'); `node_body` (n,) gives each node's body
    index into `bodies`."""

    bodies: tuple[str, ...]
    node_body: np.ndarray
    conditional: tuple[str, ...]
    free: tuple[str, ...]


def brief(body: str, shown: int = 3) -> str:
    """A body's name (its parts' names joined with '+') for a message: its first `shown`
    parts and how many more there are. A wrist's carpus fused to its hand is one body of
    some forty parts (bones, implant, cartilage layers), and its whole name made a solver's
    error two thousand characters long."""
    parts = body.split("+")
    if len(parts) <= shown + 1:
        return body
    return f"{'+'.join(parts[:shown])} and {len(parts) - shown} more parts"


def listing(bodies: tuple[str, ...]) -> str:
    """Bodies' names for a message, each `brief`, separated by semicolons."""
    return "; ".join(brief(b) for b in bodies)


class _Union:
    def __init__(self, n: int) -> None:
        self.parent = np.arange(n)

    def find(self, i: int) -> int:
        root = i
        while self.parent[root] != root:
            root = self.parent[root]
        self.parent[i] = root
        return root

    def join(self, a: int, b: int) -> None:
        ra, rb = self.find(a), self.find(b)
        if ra != rb:
            self.parent[max(ra, rb)] = min(ra, rb)


def _two_way(spring: SpringSet) -> bool:
    """Whether a spring set resists both stretching and shortening near zero elongation."""
    e, f = spring.elongation, spring.force
    below = (
        np.interp(-1e-6, e, f)
        if e[0] < 0
        else f[0] - (f[1] - f[0]) / (e[1] - e[0]) * (e[0] + 1e-6)
    )
    above = (
        np.interp(1e-6, e, f)
        if e[-1] > 0
        else f[-1] + (f[-1] - f[-2]) / (e[-1] - e[-2]) * (1e-6 - e[-1])
    )
    return bool(below < np.interp(0.0, e, f) < above)


def holding(model: FEModel, step: int = 0) -> Holding:
    """Return how the bodies of `model` are held in step `step` (0-based)."""
    n = model.n_nodes
    part_of_node = np.full(n, -1)
    names: list[str] = []
    index: dict[str, int] = {}
    for block in model.blocks:
        name = block.part or block.name
        k = index.setdefault(name, len(names))
        if k == len(names):
            names.append(name)
        part_of_node[np.unique(block.connectivity)] = k
    orphans = np.flatnonzero(part_of_node < 0)
    part_of_node[orphans] = len(names) + np.arange(len(orphans))
    names += [f"node {model.node_ids[i]}" for i in orphans]
    union = _Union(len(names))
    # a node shared by blocks of two parts is labelled by the later block: join the labels
    # found on each block's nodes, so that parts sharing nodes are one body
    for block in model.blocks:
        k = index[block.part or block.name]
        for other in np.unique(part_of_node[block.connectivity]):
            union.join(k, int(other))

    def parts_of(nodes: np.ndarray) -> np.ndarray:
        return np.unique(part_of_node[nodes])

    def surface_parts(name: str) -> np.ndarray:
        faces = model.surface_faces(name)
        return parts_of(np.concatenate([f.ravel() for f in faces.values()]))

    conditional_links: list[tuple[int, int]] = []
    for spring in model.springs:
        pairs = np.unique(part_of_node[spring.nodes], axis=0)
        if _two_way(spring):
            for a, b in pairs:
                union.join(int(a), int(b))
        else:
            conditional_links += [(int(a), int(b)) for a, b in pairs]
    for connectors in model.connectors:
        for a, b in np.unique(part_of_node[connectors.nodes], axis=0):
            union.join(int(a), int(b))
    for eq in model.equations:
        first, *others = parts_of(eq.nodes)
        for other in others:
            union.join(int(first), int(other))
    for tie in model.ties:
        for a in surface_parts(tie.slave):
            for b in surface_parts(tie.master):
                union.join(int(a), int(b))
    for pair in model.contacts:
        conditional_links += [
            (int(a), int(b)) for a in surface_parts(pair.slave) for b in surface_parts(pair.master)
        ]
    roots = np.array([union.find(i) for i in range(len(names))])
    supported: dict[int, set[int]] = {}  # body root -> axes its supports hold
    if model.steps:
        for bc in model.steps[step].boundaries:
            for p in parts_of(model.node_set(bc.nodes)):
                supported.setdefault(int(roots[p]), set()).update(bc.axes)
    body_roots = np.unique(roots)
    body_names = tuple("+".join(names[i] for i in np.flatnonzero(roots == r)) for r in body_roots)
    body_of_root = {int(r): k for k, r in enumerate(body_roots)}
    lookup = np.full(len(roots), -1)
    lookup[body_roots] = np.arange(len(body_roots))
    node_body = lookup[roots[part_of_node]]
    # held: supported along all three axes; a body supported along some only, or reached
    # from a support through contact or one-way springs, is held conditionally
    grounded = {r for r, axes in supported.items() if len(axes) == 3}
    reach = set(supported)
    changed = True
    while changed:
        changed = False
        for a, b in conditional_links:
            ra, rb = int(roots[a]), int(roots[b])
            if (ra in reach) != (rb in reach):
                reach |= {ra, rb}
                changed = True
    conditional = tuple(
        body_names[body_of_root[r]] for r in sorted(reach - grounded) if r in body_of_root
    )
    free = tuple(body_names[k] for k, r in enumerate(body_roots) if int(r) not in reach)
    return Holding(body_names, node_body, conditional, free)
