"""AutoCAD DXF drawings as planar straight-line graphs, read through `ezdxf <https://ezdxf.mozman.at>`_.

``read_dxf(path)`` (also :func:`jaxmesh.io.read_pslg` / :func:`jaxmesh.io.read` and
``jaxmesh triangulate part.dxf``) reads the model space of an ASCII or binary DXF:

- **Entities**: LINE; LWPOLYLINE and 2D POLYLINE (bulges are circular arcs); 3D
  POLYLINE (its vertices); ARC; CIRCLE; ELLIPSE; SPLINE; INSERT and MINSERT (block
  references, exploded by ezdxf's ``virtual_entities`` with the block's transform,
  nested blocks too, 16 levels at most). Everything else (TEXT, MTEXT, DIMENSION,
  HATCH, POINT, polyface meshes, ...) is skipped and counted in
  :attr:`DXFInfo.skipped`. Coordinates are taken in the WCS and projected on its
  XY plane (an entity whose extrusion is not +-Z is projected with a warning).
- **Curves to chords**: circular arcs (ARC, CIRCLE, bulges) get points exactly on
  the circle, as few as keep every chord's sagitta (its largest distance to the
  arc) <= ``tolerance`` and every chord's angle <= 22.5 degrees (so a circle has
  at least 16 chords, however small); ELLIPSE and SPLINE are flattened by ezdxf's own
  ``flattening(tolerance)``. ``tolerance=None`` (default) is 1e-3 of the
  diagonal of the bounding box of the entities read (their end, control and
  polyline points, arcs' and ellipses' centres +- radius; not the header's
  $EXTMIN/$EXTMAX, which many exporters leave at the paper size).
- **Welding**: vertices closer than ``weld`` (default 1e-6 of the diagonal) are
  merged into one shared vertex (the first one read keeps its coordinates), so
  that a LINE ending where an ARC starts joins it; zero-length and repeated
  segments are then dropped. Polylines that close geometrically but not by their
  flag close too.
- **T-junctions**: an entity on which another one ends (within ``weld``, away
  from its own ends: a LINE ending on a side, a line ending on a circle between
  its chord points) is split there, so that both share the vertex.
- **Loops and holes**: after the dangling chains are pruned, each connected set
  of segments is a loop, bounded by its outer face (a simple ring, or loops that
  share vertices, or a loop split by a chord such as a bend line). The loops are
  those of the drawing as its entities join end to end (before the T-junction
  splits). Each face of the final graph gets a point strictly inside it and
  outside the loops nested in it (the scanline of :mod:`jaxmesh.io._interior`,
  over the face and those loops, checked with the exact point-in-ring test);
  a face whose point is inside an even number (>= 2) of loops is a hole, and the
  point goes to ``PSLG.holes``. So a circle inside a plate is a hole, a line
  across a plate leaves both parts, a line across a hole cuts it in two holes,
  and parts drawn side by side are separate outer loops (Triangle's ``-p`` then
  removes what is outside them all).
- **Open curves and dangling segments** (chains that close no loop) are kept as
  segments: the triangulation conforms to them, but they bound nothing. A
  warning counts them.
- **Crossings are not split here**: entities that cross make segments that
  :func:`jaxmesh.triangulate` refuses, naming them;
  ``triangulate(..., split_intersections=True)`` (CLI ``--split-intersections``)
  inserts the vertices there (the holes are found before that split).
- **Layers to markers**: ``segment_data["marker"]`` is ``1 + k`` where ``k`` is
  the segment's layer's place in :attr:`DXFInfo.layers` (the layer names of the
  segments, sorted case-insensitively; DXF layer names are case-insensitive).
  ``segment_data["entity"]`` is the index, in model-space order, of the entity
  it comes from (for an exploded block, the INSERT's). Entities inside a block
  keep their own layer.

Errors: a missing file raises a ``MeshError`` that is also a ``FileNotFoundError``; a file ezdxf cannot
read raises :class:`~jaxmesh.MeshError` naming the path and the line ezdxf gives (its "near line"), else the
first bad code / value pair (:mod:`jaxmesh.io._dxf_check`); a file ezdxf reads is checked pair by pair too (a
``nan`` or ``inf`` coordinate names its line); without ezdxf, a ``MeshError`` says to ``pip install jaxmesh[dxf]``.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import warnings

import numpy as np

from ..errors import MeshError
from ..mesh import PSLG
from ._common import read_bytes, reading
from ._dxf_check import check_dxf_text, section_line
from ._interior import point_in_ring, ring_area2

__all__ = ["read_dxf", "DXFInfo"]

_MAX_BLOCK_DEPTH = 16
_MAX_CHORD_ANGLE = math.pi / 8


@dataclasses.dataclass(frozen=True)
class DXFInfo:
    """What :func:`read_dxf` read. ``layers[k]`` is the layer of segment marker ``k + 1``."""

    layers: tuple[str, ...]
    tolerance: float
    weld: float
    n_entities: int  # model-space entities (an INSERT counts once) that gave segments
    skipped: dict  # DXF type -> count of entities skipped
    n_rings: int  # closed loops (simple rings, and split or touching loops)
    n_holes: int
    n_open_segments: int  # segments on no loop (open curves, dangling chains)


def _ezdxf():
    try:
        import ezdxf
    except ImportError:
        raise MeshError("reading DXF files needs ezdxf: install ezdxf (pip install jaxmesh[dxf])") from None
    return ezdxf


def _open(path: str):
    """The ezdxf document and the file's lines (None for a binary DXF).

    What ezdxf refuses is reported with the line its message names (ezdxf's "near line"), else the first bad
    pair of :func:`check_dxf_text`; a file ezdxf reads is then checked pair by pair (ezdxf takes ``nan``)."""
    ezdxf = _ezdxf()
    data = read_bytes(path)
    try:
        doc = ezdxf.readfile(path)
    except Exception as e:  # noqa: BLE001  (ezdxf's errors, whatever they are, leave as MeshError)
        m = re.search(r"line:?\s*(\d+)", str(e))
        line = int(m.group(1)) if m else None
        if line is None:
            try:
                check_dxf_text(data)
                line = 1
            except MeshError as bad:
                line = bad.line
        raise MeshError(f"not a readable DXF file: {type(e).__name__}: {str(e).strip()}", path=path, line=line) from None
    with reading(path, "DXF"):
        return doc, check_dxf_text(data)


# --------------------------------------------------------------------------- entities -> point chains


class _Snap:
    """The entities' end and polyline points, to split an entity where another one ends on it (T-junctions)."""

    def __init__(self, points: np.ndarray, weld: float):
        from scipy.spatial import cKDTree

        self.points, self.weld = points, weld
        self.tree = cKDTree(points) if len(points) and weld > 0 else None

    def on_segments(self, a, b) -> list[np.ndarray]:
        """For each segment a[i]-b[i]: the points strictly inside it (farther than weld from its ends,
        within weld of it), in order from a[i] to b[i]."""
        a, b = np.asarray(a, float).reshape(-1, 2), np.asarray(b, float).reshape(-1, 2)
        out = [np.zeros((0, 2))] * len(a)
        if self.tree is None or len(a) == 0:
            return out
        d = b - a
        length = np.hypot(d[:, 0], d[:, 1])
        lists = self.tree.query_ball_point(0.5 * (a + b), 0.5 * length + self.weld)
        counts = np.array([len(x) for x in lists])
        if counts.sum() == 0:
            return out
        seg = np.repeat(np.arange(len(a)), counts)
        q = self.points[np.concatenate([x for x in lists if len(x)]).astype(np.int64)]
        ln, ds = length[seg], d[seg]
        t = np.einsum("ij,ij->i", q - a[seg], ds) / np.where(ln > 0, ln, 1)
        off = np.abs(ds[:, 0] * (q[:, 1] - a[seg, 1]) - ds[:, 1] * (q[:, 0] - a[seg, 0])) / np.where(ln > 0, ln, 1)
        keep = (ln > 2 * self.weld) & (off <= self.weld) & (t > self.weld) & (t < ln - self.weld)
        for i in np.unique(seg[keep]):
            sel = keep & (seg == i)
            out[i] = q[sel][np.argsort(t[sel], kind="stable")]
        return out

    def on_arc(self, cx, cy, r, a0, sweep) -> np.ndarray:
        """The angles (from a0, in the sweep's direction) of the points on the arc strictly inside it."""
        if self.tree is None or r <= self.weld:
            return np.zeros(0)
        q = self.points[self.tree.query_ball_point((cx, cy), r + self.weld)].reshape(-1, 2)
        q = q[np.abs(np.hypot(q[:, 0] - cx, q[:, 1] - cy) - r) <= self.weld]
        sign = 1.0 if sweep > 0 else -1.0
        rel = np.sort((sign * (np.arctan2(q[:, 1] - cy, q[:, 0] - cx) - a0)) % (2 * math.pi))
        rel = rel[(rel * r > self.weld) & ((abs(sweep) - rel) * r > self.weld)]
        return a0 + sign * rel


def _arc_points(cx, cy, r, a0, sweep, tol, snap: _Snap | None = None) -> np.ndarray:
    """Points on the circle from angle ``a0`` over ``sweep`` radians (signed), sagitta <= tol, through
    the points of ``snap`` that lie on the arc."""
    step = _MAX_CHORD_ANGLE
    if r > tol:
        step = min(step, 2.0 * math.acos(1.0 - tol / r))
    cuts = [a0] + ([] if snap is None else snap.on_arc(cx, cy, r, a0, sweep).tolist()) + [a0 + sweep]
    parts = []
    for lo, hi in zip(cuts[:-1], cuts[1:]):
        n = max(1, math.ceil(abs(hi - lo) / step - 1e-9))
        parts.append(lo + (hi - lo) * np.arange(n + (hi == cuts[-1])) / n)
    t = np.concatenate(parts)
    return np.column_stack([cx + r * np.cos(t), cy + r * np.sin(t)])


def _bulge_points(points_b, closed: bool, tol, snap: _Snap | None = None) -> np.ndarray:
    """A polyline's (x, y, bulge) rows as points, each bulge's arc discretised (endpoints exact)."""
    pts = [(float(x), float(y), float(b)) for x, y, b in points_b]
    if closed and len(pts) > 1:
        pts.append(pts[0][:2] + (0.0,))
    out = [np.array([pts[0][:2]])] if pts else []
    xy = np.array([p[:2] for p in pts]).reshape(-1, 2)
    inner = snap.on_segments(xy[:-1], xy[1:]) if snap is not None else [np.zeros((0, 2))] * max(len(xy) - 1, 0)
    for i, ((x0, y0, b), (x1, y1, _)) in enumerate(zip(pts[:-1], pts[1:])):
        dx, dy = x1 - x0, y1 - y0
        c = math.hypot(dx, dy)
        if b == 0.0 or c == 0.0:
            out.append(np.concatenate([inner[i], [(x1, y1)]]))
            continue
        # bulge = tan(theta / 4), theta the arc's signed angle; the centre is to the left for b > 0
        k = (1.0 - b * b) / (4.0 * b)
        cx, cy = 0.5 * (x0 + x1) - dy * k, 0.5 * (y0 + y1) + dx * k
        r = c * (1.0 + b * b) / (4.0 * abs(b))
        arc = _arc_points(cx, cy, r, math.atan2(y0 - cy, x0 - cx), 4.0 * math.atan(b), tol, snap)
        arc[-1] = x1, y1
        out.append(arc[1:])
    return np.concatenate(out) if out else np.zeros((0, 2))


def _to_wcs(e, pts: np.ndarray, z: float = 0.0) -> np.ndarray:
    """OCS points (x, y) at elevation z of entity e, in the WCS's XY plane."""
    ext = e.dxf.get("extrusion", None)
    if ext is None or (abs(ext[0]) < 1e-12 and abs(ext[1]) < 1e-12 and ext[2] > 0):
        return pts
    from ezdxf.math import OCS

    if abs(ext[0]) > 1e-9 or abs(ext[1]) > 1e-9:
        warnings.warn(f"DXF {e.dxftype()} (handle {e.dxf.handle}) is not in the XY plane; projected on it", stacklevel=4)
    w = OCS(ext).points_to_wcs([(x, y, z) for x, y in pts.tolist()])
    return np.array([(v.x, v.y) for v in w]).reshape(-1, 2)


def _in_wcs(e) -> bool:
    ext = e.dxf.get("extrusion", None)
    return ext is None or (abs(ext[0]) < 1e-12 and abs(ext[1]) < 1e-12 and ext[2] > 0)


def _entity_chains(e, tol: float, snap: _Snap | None = None, inner=None):
    """Point chains ``(k, 2)`` of one primitive entity, or None when the type is not read. ``inner``:
    for a LINE, the points to split it at (found by :meth:`_Snap.on_segments` for all LINEs at once)."""
    t = e.dxftype()
    snap = snap if _in_wcs(e) else None  # T-junctions are looked for in the WCS only
    if t == "LINE":
        s, f = e.dxf.start, e.dxf.end
        mid = inner if inner is not None and snap is not None else np.zeros((0, 2))
        return [np.concatenate([[(s.x, s.y)], mid, [(f.x, f.y)]])]
    if t in ("ARC", "CIRCLE"):
        c, r = e.dxf.center, float(e.dxf.radius)
        if t == "CIRCLE":
            a0, sweep = 0.0, 2.0 * math.pi
        else:
            a0 = math.radians(e.dxf.start_angle)
            sweep = math.radians((e.dxf.end_angle - e.dxf.start_angle) % 360.0) or 2.0 * math.pi
        pts = _arc_points(c.x, c.y, r, a0, sweep, tol, snap)
        if t == "CIRCLE":
            pts[-1] = pts[0]
        return [_to_wcs(e, pts, c.z)]
    if t == "LWPOLYLINE":
        pts = _bulge_points(e.get_points("xyb"), bool(e.closed), tol, snap)
        return [_to_wcs(e, pts, float(e.dxf.elevation))]
    if t == "POLYLINE":
        if e.is_2d_polyline:
            rows = [(v.dxf.location.x, v.dxf.location.y, v.dxf.bulge) for v in e.vertices if not v.dxf.flags & 16]
            z = float(e.dxf.elevation.z) if e.dxf.hasattr("elevation") else 0.0
            return [_to_wcs(e, _bulge_points(rows, bool(e.is_closed), tol, snap), z)]
        if e.is_3d_polyline:
            rows = [(v.dxf.location.x, v.dxf.location.y, 0.0) for v in e.vertices]
            return [_bulge_points(rows, bool(e.is_closed), tol, snap)] if rows else [np.zeros((0, 2))]
        return None  # polyface / polygon mesh
    if t in ("ELLIPSE", "SPLINE"):
        pts = np.array([(v.x, v.y) for v in e.flattening(tol)]).reshape(-1, 2)
        if t == "SPLINE" and e.closed and len(pts):
            pts = np.concatenate([pts, pts[:1]])
        return [pts]
    return None


def _node_points(e) -> list:
    """Where entity ``e`` ends (and its polyline vertices): the points another entity may be split at."""
    t = e.dxftype()
    if not _in_wcs(e):
        return []
    if t == "LINE":
        return [e.dxf.start, e.dxf.end]
    if t == "ARC":
        return [e.start_point, e.end_point]
    if t == "LWPOLYLINE":
        return list(e.get_points("xy"))
    if t == "POLYLINE" and (e.is_2d_polyline or e.is_3d_polyline):
        return [v.dxf.location for v in e.vertices]
    if t == "ELLIPSE":
        return [e.start_point, e.end_point]
    if t == "SPLINE":
        pts = list(e.control_points) or list(e.fit_points)  # a clamped spline ends at its end control points
        return [pts[0], pts[-1]] if pts else []
    return []


def _primitives(e, depth: int = 0):
    """``e`` itself, or for a block reference the entities it stands for (recursively)."""
    t = e.dxftype()
    if t != "INSERT":
        yield e
        return
    if depth >= _MAX_BLOCK_DEPTH:
        raise MeshError(f"block references nested deeper than {_MAX_BLOCK_DEPTH} (INSERT handle {e.dxf.handle})")
    for ins in e.multi_insert() if e.mcount > 1 else (e,):
        for v in ins.virtual_entities():
            yield from _primitives(v, depth + 1)


def _box_points(e) -> list:
    """A few points whose bounding box holds entity ``e`` (for the default tolerance; OCS taken as WCS)."""
    t = e.dxftype()
    if t == "LINE":
        return [e.dxf.start, e.dxf.end]
    if t in ("ARC", "CIRCLE"):
        c, r = e.dxf.center, e.dxf.radius
        return [(c.x - r, c.y - r), (c.x + r, c.y + r)]
    if t == "LWPOLYLINE":
        return list(e.get_points("xy"))
    if t == "POLYLINE":
        return [v.dxf.location for v in e.vertices]
    if t == "ELLIPSE":
        c, r = e.dxf.center, e.dxf.major_axis.magnitude
        return [(c.x - r, c.y - r), (c.x + r, c.y + r)]
    if t == "SPLINE":
        return list(e.control_points) + list(e.fit_points)
    return []


def _diagonal(entities) -> float:
    pts = [(float(q[0]), float(q[1])) for e in entities for q in _box_points(e)]
    if not pts:
        return 0.0
    a = np.array(pts)
    return float(np.hypot(*(a.max(axis=0) - a.min(axis=0))))


def _collect(msp, tolerance, weld):
    """Chains, their layers and entity indices, the skipped counts, and the tolerances used."""
    prims = [(i, e) for i, top in enumerate(msp) for e in _primitives(top)]
    diag = _diagonal([e for _, e in prims])
    tol = 1e-3 * diag if tolerance is None else float(tolerance)
    if not (tol > 0 and math.isfinite(tol)):
        raise MeshError(f"the chord tolerance must be a finite number > 0, got {tolerance!r}"
                        + (" (the drawing has no extent)" if tolerance is None else ""))
    weld = 1e-6 * diag if weld is None else float(weld)
    if not (weld >= 0 and math.isfinite(weld)):
        raise MeshError(f"weld must be a finite number >= 0, got {weld!r}")
    nodes = [(float(q[0]), float(q[1])) for _, e in prims for q in _node_points(e)]
    snap = _Snap(np.array(nodes, np.float64).reshape(-1, 2), weld)
    lines = [k for k, (_, e) in enumerate(prims) if e.dxftype() == "LINE"]
    ends = np.array([[(e.dxf.start.x, e.dxf.start.y), (e.dxf.end.x, e.dxf.end.y)] for e in (prims[k][1] for k in lines)])
    line_inner = dict(zip(lines, snap.on_segments(ends[:, 0], ends[:, 1]))) if lines else {}
    plain, chains, layers, sources, skipped = [], [], [], [], {}
    for k, (i, e) in enumerate(prims):
        got = _entity_chains(e, tol)
        if got is None:
            skipped[e.dxftype()] = skipped.get(e.dxftype(), 0) + 1
            continue
        split = _entity_chains(e, tol, snap, line_inner.get(k)) if snap.tree is not None else got
        for c, d in zip(got, split):
            if len(c) >= 2:
                plain.append(c)
                chains.append(d)
                layers.append(str(e.dxf.layer))
                sources.append(i)
    return plain, chains, layers, sources, skipped, tol, weld


# --------------------------------------------------------------------------- chains -> PSLG


def _weld(points: np.ndarray, weld: float) -> np.ndarray:
    """Cluster label of each point (the smallest index in its cluster), points within ``weld`` joined."""
    n = len(points)
    if n == 0 or weld == 0:
        _, first, inv = np.unique(points, axis=0, return_index=True, return_inverse=True)
        return first[inv.ravel()]
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    pairs = cKDTree(points).query_pairs(weld, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, comp = connected_components(graph, directed=False)
    first = np.full(comp.max() + 1, n)
    np.minimum.at(first, comp, np.arange(n))
    return first[comp]


def _graph(chains, layer_of, sources, weld):
    """Vertices, unique segments (first occurrence kept), their layer and entity."""
    pts = np.concatenate(chains)
    label = _weld(pts, weld)
    offsets = np.cumsum([0] + [len(c) for c in chains])
    seg, seg_chain = [], []
    for k in range(len(chains)):
        ids = label[offsets[k] : offsets[k + 1]]
        e = np.column_stack([ids[:-1], ids[1:]])
        e = e[e[:, 0] != e[:, 1]]
        seg.append(e)
        seg_chain.append(np.full(len(e), k))
    seg, seg_chain = np.concatenate(seg), np.concatenate(seg_chain)
    _, keep = np.unique(np.sort(seg, axis=1), axis=0, return_index=True)
    keep = np.sort(keep)
    seg, seg_chain = seg[keep], seg_chain[keep]
    used, inverse = np.unique(seg.ravel(), return_inverse=True)
    vertices = pts[used]
    segments = inverse.reshape(-1, 2).astype(np.int64)
    return vertices, segments, [layer_of[k] for k in seg_chain], np.asarray(sources, np.int64)[seg_chain]


def _components(n: int, segments: np.ndarray):
    """The connected sets of segments left after pruning dangling chains (segment index arrays), and the
    number of segments pruned (open curves, and chains hanging from loops)."""
    adj = [[] for _ in range(n)]
    for s, (a, b) in enumerate(segments.tolist()):
        adj[a].append((b, s))
        adj[b].append((a, s))
    alive = np.ones(len(segments), bool)
    deg = np.array([len(x) for x in adj])
    stack = list(np.flatnonzero(deg == 1))
    while stack:  # each pop removes at most one segment: at most len(segments) + n pops
        v = stack.pop()
        if deg[v] != 1:
            continue
        for w, s in adj[v]:
            if alive[s]:
                alive[s] = False
                deg[v] -= 1
                deg[w] -= 1
                if deg[w] == 1:
                    stack.append(w)
    seen = np.zeros(n, bool)
    comps = []
    for start in np.flatnonzero(deg > 0):
        if seen[start]:
            continue
        segs, queue = set(), [start]
        seen[start] = True
        while queue:  # each vertex is queued once
            v = queue.pop()
            for w, s in adj[v]:
                if alive[s]:
                    segs.add(s)
                    if not seen[w]:
                        seen[w] = True
                        queue.append(w)
        comps.append(np.array(sorted(segs)))
    return comps, int(np.count_nonzero(~alive))


def _loops(vertices: np.ndarray, segments: np.ndarray):
    """``(outer, faces, n_pruned)``: each component's outer boundary (a polygon), its bounded faces
    (polygons), and the number of pruned segments."""
    comps, n_pruned = _components(len(vertices), segments)
    outer, faces = [], []
    for c in comps:
        ring = _simple_ring(segments[c])
        if ring is not None:  # one face: the ring itself
            p = vertices[ring]
            o, f = (p[::-1], p) if ring_area2(p) > 0 else (p, p[::-1])
            outer.append(o)
            faces.append([f])
            continue
        o, f = _faces(vertices, segments[c])
        outer.append(vertices[o])
        faces.append([vertices[x] for x in f])
    return outer, faces, n_pruned


def _simple_ring(segs: np.ndarray):
    """The vertex loop of segments that form one simple cycle (every vertex on two of them), else None."""
    verts, deg = np.unique(segs, return_counts=True)
    if np.any(deg != 2) or len(segs) < 3:
        return None
    nxt = {}
    for a, b in segs.tolist():
        nxt.setdefault(a, []).append(b)
        nxt.setdefault(b, []).append(a)
    loop, prev, cur = [int(segs[0, 0])], -1, int(segs[0, 0])
    for _ in range(len(segs)):
        a, b = nxt[cur]
        prev, cur = cur, (b if a == prev else a)
        if cur == loop[0]:
            break
        loop.append(cur)
    return np.array(loop) if len(loop) == len(segs) else None


def _faces(vertices: np.ndarray, segs: np.ndarray):
    """The faces of one connected plane graph (segments ``segs``, no crossings): ``(outer, bounded)``
    vertex index loops; the outer one runs clockwise around the component, the bounded ones
    counter-clockwise (a bridge is walked both ways)."""
    k = len(segs)
    frm, to = np.concatenate([segs[:, 0], segs[:, 1]]), np.concatenate([segs[:, 1], segs[:, 0]])
    d = vertices[to] - vertices[frm]
    order = np.lexsort((np.arctan2(d[:, 1], d[:, 0]), frm))  # half-edges by tail, then counter-clockwise
    pos = np.empty(2 * k, np.int64)
    pos[order] = np.arange(2 * k)
    first = np.searchsorted(frm[order], frm[order], side="left")  # group start of each sorted slot
    count = np.bincount(frm, minlength=len(vertices))[frm[order]]
    twin = np.concatenate([np.arange(k, 2 * k), np.arange(k)])
    p = pos[twin]  # the reverse half-edge's slot at the head; next: the one clockwise before it
    nxt = np.empty(2 * k, np.int64)
    nxt[np.arange(2 * k)] = order[first[p] + (p - first[p] - 1) % count[p]]
    seen = np.zeros(2 * k, bool)
    faces, areas = [], []
    for h in range(2 * k):
        if seen[h]:
            continue
        loop = []
        for _ in range(2 * k):  # a face has at most 2k half-edges
            seen[h] = True
            loop.append(frm[h])
            h = nxt[h]
            if seen[h]:
                break
        faces.append(np.array(loop))
        areas.append(ring_area2(vertices[faces[-1]]))
    out = int(np.argmin(areas))
    return faces[out], [f for i, f in enumerate(faces) if i != out and areas[i] > 0]


def _contains(polys, q, lo, hi) -> int:
    """How many of ``polys`` (with bounding boxes lo, hi) hold ``q`` strictly inside."""
    cand = np.flatnonzero(np.all((lo <= q) & (q <= hi), axis=1))
    return sum(point_in_ring(q, polys[i]) == 1 for i in cand)


def _depths(polys):
    """For each loop polygon: how many of the others contain it, and its innermost container (-1 for none)."""
    lo = np.array([p.min(axis=0) for p in polys]).reshape(-1, 2)
    hi = np.array([p.max(axis=0) for p in polys]).reshape(-1, 2)
    area = np.array([abs(ring_area2(p)) for p in polys])
    depth, parent = np.zeros(len(polys), np.int64), np.full(len(polys), -1)
    for j, pj in enumerate(polys):
        cand = np.flatnonzero(np.all(lo <= lo[j], axis=1) & np.all(hi >= hi[j], axis=1) & (area > area[j]))
        for i in cand:
            side = 0
            for q in pj[: min(len(pj), 8)]:  # a vertex on loop i (a touching T) is ambiguous: try the next
                side = point_in_ring(q, polys[i])
                if side:
                    break
            if side == 1:
                depth[j] += 1
                if parent[j] < 0 or area[i] < area[parent[j]]:
                    parent[j] = i
    return depth, parent


def _seed(outer: np.ndarray, inner: list[np.ndarray], max_lines: int = 16):
    """A point strictly inside ``outer`` and outside every ring of ``inner`` (nested in it), or None."""
    if not inner:  # the vertex mean first: inside any convex ring, such as a circle's chords
        q = outer.mean(axis=0)
        if point_in_ring(q, outer) == 1:
            return q
    rings = [outer] + inner
    p = np.concatenate(rings)
    r = np.concatenate([np.roll(q, -1, axis=0) for q in rings])
    ys = np.unique(p[:, 1])
    if len(ys) < 2:
        return None
    gaps = np.diff(ys)
    lo = np.array([c.min(axis=0) for c in inner]).reshape(-1, 2)
    hi = np.array([c.max(axis=0) for c in inner]).reshape(-1, 2)
    best, best_score = None, -np.inf
    for tried, k in enumerate(np.argsort(-gaps, kind="stable")[:max_lines]):
        if best is not None and tried >= 3:
            break  # three of the tallest gaps looked at: keep the best point found
        y = 0.5 * (ys[k] + ys[k + 1])
        if not ys[k] < y < ys[k + 1]:
            continue
        cut = (p[:, 1] < y) != (r[:, 1] < y)
        a, b = p[cut], r[cut]
        xs = np.sort(a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1]))
        widths = xs[1::2] - xs[0::2][: len(xs) // 2]
        for j in np.argsort(-widths)[:4]:
            score = min(widths[j], gaps[k])
            if score <= best_score:
                break
            q = np.array([0.5 * (xs[2 * j] + xs[2 * j + 1]), y])
            near = np.flatnonzero(np.all((lo <= q) & (q <= hi), axis=1))  # the inner rings whose box holds q
            if point_in_ring(q, outer) == 1 and all(point_in_ring(q, inner[c]) == -1 for c in near):
                best, best_score = q, score
                break
    return best


def _hole_seeds(loops, outer, faces, source) -> list:
    """A seed in each face of the final graph (``outer``, ``faces``: its components' outer boundaries and
    bounded faces) that lies inside an even number (>= 2) of the drawing's ``loops``, away from the
    components nested in that face. ``loops=None``: the loops are the components' outer boundaries (no
    T-junction was split), so a face's count is its component's depth + 1 and only those are seeded."""
    if loops is not None:
        lo = np.array([p.min(axis=0) for p in loops]).reshape(-1, 2)
        hi = np.array([p.max(axis=0) for p in loops]).reshape(-1, 2)
    depth, parent = _depths(outer)
    holes = []
    for j, comp_faces in enumerate(faces):
        if loops is None and depth[j] % 2 == 0:
            continue  # material (or the exterior)
        children = np.flatnonzero(parent == j)
        for k, face in enumerate(comp_faces):
            inner = [outer[c] for c in children if len(comp_faces) == 1 or point_in_ring(outer[c][0], face) == 1]
            q = _seed(face, inner)
            if q is None:
                warnings.warn(f"{source}: no point found inside face {k} of loop {j}; if it is a hole, it is not "
                              "removed", stacklevel=3)
                continue
            c = depth[j] + 1 if loops is None else _contains(loops, q, lo, hi)
            if c >= 2 and c % 2 == 0:
                holes.append(q)
    return holes


def read_dxf(path, *, tolerance: float | None = None, weld: float | None = None, return_info: bool = False):
    """Read a DXF drawing's model space as a :class:`~jaxmesh.PSLG` (module docstring: what and how).

    tolerance: chord tolerance for arcs and curves, in drawing units (default 1e-3
    of the drawing's diagonal). weld: distance below which vertices merge (default
    1e-6 of the diagonal; 0 merges only equal points). return_info: also return a
    :class:`DXFInfo` (layer names of the markers, tolerances used, counts).
    """
    spath = os.fspath(path)
    doc, lines = _open(spath)
    at = section_line(lines, "ENTITIES")  # the line named by errors about the drawing as a whole
    try:
        plain, chains, layers, sources, skipped, tol, wtol = _collect(doc.modelspace(), tolerance, weld)
        if not chains:
            raise MeshError(f"no LINE, ARC, CIRCLE, polyline, ELLIPSE or SPLINE in the model space (skipped: {skipped})")
        vertices, segments, seg_layer, seg_entity = _graph(chains, layers, sources, wtol)
    except MeshError as e:
        raise MeshError(str(e), path=spath, line=at) from None
    except Exception as e:  # noqa: BLE001  (ezdxf on an entity it cannot explode or flatten)
        raise MeshError(f"cannot read the drawing's entities: {type(e).__name__}: {e}", path=spath, line=at) from None
    names = tuple(sorted(set(seg_layer), key=lambda s: (s.casefold(), s)))
    marker = {name: k + 1 for k, name in enumerate(names)}
    outer, faces, n_open = _loops(vertices, segments)
    split = any(len(a) != len(b) for a, b in zip(plain, chains))  # some T-junction was split
    loops = _loops(*_graph(plain, layers, sources, wtol)[:2])[0] if split else None  # the drawing's, end to end
    holes = _hole_seeds(loops, outer, faces, spath) if outer else []
    n_loops = len(outer if loops is None else loops)
    if n_open:
        warnings.warn(f"{spath}: {n_open} segment(s) on open curves or dangling chains are kept as segments "
                      "(they bound no hole)", stacklevel=2)
    pslg = PSLG(vertices, segments, holes=np.array(holes).reshape(-1, 2),
                segment_data={"marker": np.array([marker[s] for s in seg_layer], np.int64), "entity": seg_entity})
    if not return_info:
        return pslg
    used = len(set(seg_entity.tolist()))
    return pslg, DXFInfo(names, tol, wtol, used, skipped, n_loops, len(holes), n_open)
