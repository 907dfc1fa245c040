"""Planar straight-line graphs from other triangulators' test formats, and back.

- earcut (mapbox/earcut fixtures): a JSON list of rings ``[[[x, y], ...], ...]``;
  ring 0 is the outer boundary, the others holes.
- poly2tri (``.dat`` testbed files): one ``x y`` per line, a polygon; each line
  reading ``HOLE`` starts a hole polygon.
- CDT (artem-ogre/CDT test inputs, ``.txt``): ``nverts nedges``, then ``nverts``
  lines ``x y`` and ``nedges`` lines ``i j`` (0-based constraint edges).

Rings are implicitly closed. Reading a ring drops a closing repeat of its first
point silently and other repeated consecutive points with a warning (they would
make zero-length segments); a hole ring left with no area (fewer than three
distinct points, or all collinear) is dropped with a warning, since it removes
nothing. Every other hole ring gets a seed point strictly inside it in
``PSLG.holes`` (see :mod:`jaxmesh.io._interior`), one per hole ring, in ring order.
Vertices are the rings' points in file order; ring ``r``'s segments join its
consecutive points and close the loop.

The writers take only PSLGs the format can say: for earcut and poly2tri, the
segments must form disjoint closed loops covering every vertex, the loop through
vertex 0 is written first (the outer ring) and every other loop needs exactly one
hole point inside it; for CDT, there must be no holes. Regions cannot be written
by any of them. Each format writes floats with ``repr`` (they read back exactly).
"""

from __future__ import annotations

import json
import math
import os
import re
import warnings

import numpy as np

from ..errors import MeshError
from ..mesh import PSLG
from ._common import atomic_open, fail, read_bytes, reading
from ._interior import interior_point, point_in_ring

__all__ = [
    "read_earcut_json",
    "write_earcut_json",
    "read_poly2tri_dat",
    "write_poly2tri_dat",
    "read_cdt_txt",
    "write_cdt_txt",
    "pslg_from_rings",
    "pslg_rings",
]

_UINT = re.compile(r"[0-9]+")  # ASCII digits only (str.isdigit also takes '²' and other scripts' digits)


# --------------------------------------------------------------------------- rings <-> PSLG


def pslg_from_rings(rings, *, what: str = "ring", source=None) -> PSLG:
    """A PSLG from an outer ring and hole rings, each ``(k, 2)`` float64 (implicitly closed).

    Cleans each ring as the module docstring says and computes one seed point
    strictly inside each remaining hole ring. ``what`` names the rings in
    messages (e.g. ``"polygon"``) and ``source`` the file, if any. Raises ``MeshError`` when the outer ring has
    no area.
    """
    verts, segs, holes = [], [], []
    dropped_dups, dropped_rings = 0, []
    offset = 0
    for r, ring in enumerate(rings):
        p = np.asarray(ring, dtype=np.float64).reshape(-1, 2)
        if len(p) > 1 and np.array_equal(p[0], p[-1]):
            p = p[:-1]  # explicitly closed
        if len(p) > 1:
            keep = np.any(p != np.roll(p, 1, axis=0), axis=1)
            dropped_dups += int(np.count_nonzero(~keep))
            p = p[keep]
        seed = interior_point(p) if len(p) >= 3 else None
        if seed is None:
            if r == 0:
                raise MeshError(f"{what} 0 (the outer boundary) encloses no area ({len(p)} distinct points)")
            dropped_rings.append(r)
            continue
        if r > 0:
            holes.append(seed)
        k = len(p)
        verts.append(p)
        segs.append(offset + np.column_stack([np.arange(k), (np.arange(k) + 1) % k]))
        offset += k
    where = f"{source}: " if source is not None else ""
    if dropped_dups:
        warnings.warn(f"{where}dropped {dropped_dups} repeated consecutive point(s) in the {what}s", stacklevel=3)
    if dropped_rings:
        head = ", ".join(map(str, dropped_rings[:10])) + (", ..." if len(dropped_rings) > 10 else "")
        warnings.warn(f"{where}dropped {len(dropped_rings)} hole {what}(s) that enclose no area ({what} {head})", stacklevel=3)
    return PSLG(
        np.concatenate(verts) if verts else np.zeros((0, 2)),
        np.concatenate(segs) if segs else np.zeros((0, 2), np.int64),
        holes=np.array(holes).reshape(-1, 2),
    )


def pslg_rings(pslg: PSLG, *, need_hole_points: bool = True) -> list[np.ndarray]:
    """The loops of a PSLG whose segments are disjoint closed loops, outer (through vertex 0) first.

    Each loop starts at its lowest vertex index and follows the segment stored as
    starting there (so ``pslg_from_rings`` output comes back in its own order).
    With ``need_hole_points``, checks that every loop but the first holds exactly
    one of ``pslg.holes`` and that no hole point lies elsewhere. Raises
    ``MeshError`` when the PSLG is not of that shape.
    """
    if not isinstance(pslg, PSLG):
        raise MeshError(f"expected a PSLG, got {type(pslg).__name__}")
    if len(pslg.regions):
        raise MeshError(f"this format cannot store regions ({len(pslg.regions)} given)")
    n, s = len(pslg.vertices), pslg.segments
    if n == 0:
        raise MeshError("the PSLG has no vertices")
    degree = np.bincount(s.ravel(), minlength=n)
    if np.any(degree != 2):
        v = int(np.flatnonzero(degree != 2)[0])
        raise MeshError(f"segments must form closed loops through every vertex, but vertex {v} is on {degree[v]} segment(s)")
    adj = [[] for _ in range(n)]
    for a, b in s.tolist():
        adj[a].append(b)
        adj[b].append(a)
    out_of = {}
    for a, b in s.tolist():
        out_of.setdefault(a, b)
    seen = np.zeros(n, bool)
    rings = []
    for start in range(n):
        if seen[start]:
            continue
        loop = [start]
        seen[start] = True
        prev, cur = start, out_of.get(start, adj[start][0])  # the stored direction, when there is one
        for _ in range(n):  # a loop has at most n vertices
            if cur == start:
                break
            loop.append(cur)
            seen[cur] = True
            a, b = adj[cur]
            prev, cur = cur, (b if a == prev else a)
        if cur != start or len(loop) < 3:
            raise MeshError(f"the segments through vertex {start} do not form a closed loop of 3 or more vertices")
        rings.append(pslg.vertices[np.array(loop)])
    if need_hole_points:
        holes = pslg.holes
        if len(holes) != len(rings) - 1:
            raise MeshError(f"{len(rings) - 1} hole loop(s) need one hole point each, got {len(holes)} hole point(s)")
        used = np.zeros(len(holes), bool)
        for r, ring in enumerate(rings[1:], 1):
            inside = [h for h in range(len(holes)) if not used[h] and point_in_ring(holes[h], ring) == 1]
            if len(inside) != 1:
                raise MeshError(f"loop {r} (through vertex {int(_first_index(pslg, ring))}) holds {len(inside)} unused hole points, needs 1")
            used[inside[0]] = True
    elif len(pslg.holes):
        raise MeshError(f"this format cannot store hole points ({len(pslg.holes)} given)")
    return rings


def _first_index(pslg: PSLG, ring: np.ndarray) -> int:
    return int(np.flatnonzero(np.all(pslg.vertices == ring[0], axis=1))[0])


def _warn_data(pslg: PSLG, fmt: str):
    keys = sorted(pslg.vertex_data) + sorted(pslg.segment_data)
    if keys:
        warnings.warn(f"{fmt} cannot store vertex or segment data; not written: {keys}", stacklevel=3)


def _r(x: float) -> str:
    """Shortest text that reads back as the same float64; integral values without '.0' (as the fixtures)."""
    return str(int(x)) if float(x).is_integer() and abs(x) < 2**53 else repr(float(x))


# --------------------------------------------------------------------------- earcut


def read_earcut_json(path) -> PSLG:
    """Read an earcut fixture (JSON list of rings of ``[x, y]``) as a :class:`~jaxmesh.PSLG`.

    Raises ``MeshError`` with the JSON error's line for invalid JSON and naming
    the ring and point for a structure that is not a list of rings of
    ``[x, y]`` number pairs.
    """
    path = os.fspath(path)
    with reading(path, "earcut JSON"):
        data = read_bytes(path)
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as e:
            raise fail(f"not UTF-8 text (byte {e.start} is {data[e.start]:#04x})", data[: e.start].count(b"\n") + 1) from None
        if not text.strip():
            raise fail("empty file", 1)
        try:
            data = json.loads(text)
        except json.JSONDecodeError as e:
            raise fail(f"invalid JSON: {e.msg} (column {e.colno})", e.lineno) from None
        if not isinstance(data, list) or not data:
            raise fail(f"expected a non-empty JSON list of rings, got {type(data).__name__}", _json_line(text, ()))
        rings = []
        for r, ring in enumerate(data):
            if not isinstance(ring, list):
                raise fail(f"ring {r} is a {type(ring).__name__}, expected a list of [x, y] points", _json_line(text, (r,)))
            for j, pt in enumerate(ring):
                if not (
                    isinstance(pt, list)
                    and len(pt) == 2
                    and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in pt)
                ):
                    raise fail(f"ring {r}, point {j}: expected [x, y] numbers, got {json.dumps(pt)[:40]}",
                               _json_line(text, (r, j)))
                if not all(math.isfinite(c) for c in pt):
                    raise fail(f"ring {r}, point {j}: {json.dumps(pt)} is not finite", _json_line(text, (r, j)))
            rings.append(np.array(ring, dtype=np.float64).reshape(-1, 2))
        try:
            return pslg_from_rings(rings, source=path)
        except MeshError as e:  # the outer ring has no area: name its line
            raise fail(str(e), _json_line(text, (0,))) from None


def _json_line(text: str, where: tuple[int, ...]) -> int:
    """The line of the JSON value at list indices ``where`` (``()``: the document) in valid JSON ``text``."""
    stack: list[int] = []
    line, fresh, i, n = 1, True, 0, len(text)
    while i < n:
        c = text[i]
        if c == "\n" or (c == "\r" and text[i + 1 : i + 2] != "\n"):
            line += 1
        elif c in " \t\r":
            pass
        elif c == ",":
            if stack:
                stack[-1] += 1
            fresh = True
        elif c in "]}":
            if stack:
                stack.pop()
            fresh = False
        else:
            if fresh and tuple(stack) == where:
                return line
            fresh = c in "[{"
            if c in "[{":
                stack.append(0)
            elif c == '"':  # skip the string (keys of objects too)
                i += 1
                while i < n and text[i] != '"':
                    i += 2 if text[i] == "\\" else 1
            elif c == ":":
                fresh = True
        i += 1
    return line


def write_earcut_json(path, pslg: PSLG) -> None:
    """Write a PSLG of closed loops (outer first, one hole point per other loop) as earcut JSON rings."""
    rings = pslg_rings(pslg)
    _warn_data(pslg, "earcut JSON")
    body = ",\n".join("[" + ",".join(f"[{_r(x)},{_r(y)}]" for x, y in ring.tolist()) + "]" for ring in rings)
    with atomic_open(path, "w", encoding="utf-8") as f:
        f.write("[\n" + body + "\n]\n")


# --------------------------------------------------------------------------- poly2tri


def read_poly2tri_dat(path) -> PSLG:
    """Read a poly2tri testbed ``.dat`` polygon (``x y`` lines, ``HOLE`` lines start holes) as a PSLG.

    CRLF line endings and blank lines are accepted. Raises ``MeshError`` with
    the line number for a line that is not two numbers or ``HOLE``.
    """
    path = os.fspath(path)
    with reading(path, "poly2tri .dat"):
        lines = read_bytes(path).decode("latin-1").splitlines()  # latin-1: no non-ASCII digit reads as a number
        rings: list[list[tuple[float, float]]] = [[]]
        first_line = None
        for lineno, raw in enumerate(lines, 1):
            tok = raw.split()
            if not tok:
                continue
            if len(tok) == 1 and tok[0].upper() == "HOLE":
                if not rings[-1]:
                    raise fail("HOLE follows an empty polygon", lineno)
                rings.append([])
                continue
            if len(tok) != 2:
                raise fail(f"expected 'x y' or 'HOLE', got {raw.strip()!r}", lineno)
            try:
                xy = (float(tok[0]), float(tok[1]))
            except ValueError:
                raise fail(f"expected two numbers 'x y', got {raw.strip()!r}", lineno) from None
            if not (math.isfinite(xy[0]) and math.isfinite(xy[1])):
                raise fail(f"point {raw.strip()!r} is not finite", lineno)
            rings[-1].append(xy)
            first_line = first_line or lineno
        if not rings[0]:
            raise fail("no points in the file", max(len(lines), 1))
        if not rings[-1]:
            raise fail("the file ends with an empty HOLE", len(lines))
        try:
            return pslg_from_rings(rings, what="polygon", source=path)
        except MeshError as e:  # the outer ring has no area: name its first line
            raise fail(str(e), first_line) from None


def write_poly2tri_dat(path, pslg: PSLG) -> None:
    """Write a PSLG of closed loops (outer first, one hole point per other loop) as a poly2tri ``.dat``."""
    rings = pslg_rings(pslg)
    _warn_data(pslg, "poly2tri .dat")
    parts = []
    for r, ring in enumerate(rings):
        if r:
            parts.append("HOLE")
        parts.extend(f"{_r(x)} {_r(y)}" for x, y in ring.tolist())
    with atomic_open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write("\n".join(parts) + "\n")


# --------------------------------------------------------------------------- CDT


def read_cdt_txt(path) -> PSLG:
    """Read an artem-ogre/CDT test input (``nverts nedges``, vertices, 0-based edges) as a PSLG (no holes).

    Raises ``MeshError`` with the line number for a bad header, a bad number, an
    edge index out of range or an edge with equal ends, and when the file ends
    early.
    """
    path = os.fspath(path)
    with reading(path, "CDT .txt"):
        text = read_bytes(path).decode("latin-1")  # latin-1: no non-ASCII digit reads as a number
        rows = [(i, line.split()) for i, line in enumerate(text.splitlines(), 1)]
        rows = [r for r in rows if r[1]]
        if not rows:
            raise fail("empty file", 1)
        lineno, tok = rows[0]
        if len(tok) != 2 or not all(_UINT.fullmatch(t) for t in tok):
            raise fail(f"expected the header 'nverts nedges', got {' '.join(tok)!r}", lineno)
        nv, ne = int(tok[0]), int(tok[1])
        body = rows[1:]
        if len(body) < nv + ne:
            last = body[-1][0] if body else lineno
            raise fail(f"header announces {nv} vertices and {ne} edges, the file has {len(body)} lines of them", last)
        if len(body) > nv + ne:
            raise fail(f"unexpected line after the {ne} edges: {' '.join(body[nv + ne][1])!r}", body[nv + ne][0])
        verts = np.empty((nv, 2))
        for j, (ln, t) in enumerate(body[:nv]):
            if len(t) != 2:
                raise fail(f"vertex {j}: expected 'x y', got {' '.join(t)!r}", ln)
            try:
                verts[j] = float(t[0]), float(t[1])
            except ValueError:
                raise fail(f"vertex {j}: expected two numbers, got {' '.join(t)!r}", ln) from None
            if not np.isfinite(verts[j]).all():
                raise fail(f"vertex {j} = {' '.join(t)!r} is not finite", ln)
        edges = np.empty((ne, 2), np.int64)
        for j, (ln, t) in enumerate(body[nv:]):
            if len(t) != 2 or not all(_UINT.fullmatch(x) for x in t):
                raise fail(f"edge {j}: expected two vertex indices 'i j', got {' '.join(t)!r}", ln)
            a, b = int(t[0]), int(t[1])
            if a >= nv or b >= nv:
                raise fail(f"edge {j} = ({a}, {b}) refers to a vertex outside 0..{nv - 1}", ln)
            if a == b:
                raise fail(f"edge {j} = ({a}, {b}) has equal ends", ln)
            edges[j] = a, b
        return PSLG(verts, edges)


def write_cdt_txt(path, pslg: PSLG) -> None:
    """Write a PSLG without holes or regions as a CDT test input (any segments, 0-based)."""
    if not isinstance(pslg, PSLG):
        raise MeshError(f"expected a PSLG, got {type(pslg).__name__}")
    if len(pslg.holes) or len(pslg.regions):
        raise MeshError(f"the CDT format cannot store holes or regions ({len(pslg.holes)} holes, {len(pslg.regions)} regions)")
    _warn_data(pslg, "CDT .txt")
    lines = [f"{len(pslg.vertices)} {len(pslg.segments)}"]
    lines += [f"{_r(x)} {_r(y)}" for x, y in pslg.vertices.tolist()]
    lines += [f"{a} {b}" for a, b in pslg.segments.tolist()]
    with atomic_open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write("\n".join(lines) + "\n")
