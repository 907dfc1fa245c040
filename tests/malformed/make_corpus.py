"""Write the malformed-file corpus of ``tests/test_malformed_files.py`` (issue 23, part 4) and its expected outcomes.

Run ``python tests/malformed/make_corpus.py`` to rewrite every file under ``tests/malformed/<format>/`` and
``tests/malformed/expected.json``; the test checks that the committed files are exactly what this script writes.
Each case is one file (or a pair: Triangle's and TetGen's ``.node`` + ``.ele``) and one expected outcome:

- ``{"error": {"line": L}}``: a ``MeshError`` whose message starts ``<path>, line L:``;
- ``{"error": {"offset": B}}``: a ``MeshError`` whose message reads ``<path>: ... (at byte offset B)`` (binary data);
- ``{"error": {}}``: a ``MeshError`` naming the path (a missing file, a directory: no line to name);
- ``{"parses": {...}}``: the reader returns, with these counts (``points``, ``triangles``, ``tets``,
  ``segments``, ``holes``, ``facets``, ``edges``, ``shape``): the valid files with odd line ends, and the few
  odd-but-valid ones.

``names`` (optional) is the file the error must name when it is not the one passed (a pair's other half).
``huge`` marks a header claiming about 10^12 items: the test also checks it is refused with little memory.
Everything here is deterministic (fixed bytes, a seeded generator, no timestamps).
"""

from __future__ import annotations

import io
import json
import random
import shutil
import struct
import sys
import zlib
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
CASES: list[dict] = []
FILES: dict[str, bytes] = {}
HUGE = 10**12

_rng = random.Random(23)
GARBAGE = bytes([0x89, 0x00, 0xFF, 0xFE]) + bytes(_rng.choice([b for b in range(256) if b not in (10, 13)]) for _ in range(196))
UNICODE = "é中文🙂 ∞ ½ １２３ ٣".encode()


def add(fmt: str, case: str, ext: str, content: bytes, reader: str, expect: dict, *, extra=None, names=None,
        huge=False, kind="file"):
    """One case: ``fmt/case.ext`` (plus ``extra``: ext -> bytes, files beside it with the same stem)."""
    rel = f"{fmt}/{case}{ext}"
    if kind == "file":
        FILES[rel] = content
    for e, data in (extra or {}).items():
        FILES[f"{fmt}/{case}{e}"] = data
    entry = {"id": f"{fmt}-{case}", "file": rel, "reader": reader, "kind": kind, **expect}
    if names:
        entry["names"] = f"{fmt}/{case}{names}"
    if huge:
        entry["huge"] = True
    CASES.append(entry)


def err(line=None, offset=None) -> dict:
    e = {}
    if line is not None:
        e["line"] = line
    if offset is not None:
        e["offset"] = offset
    return {"error": e}


def ok(**counts) -> dict:
    return {"parses": counts}


def text(lines: list[str], eol: str = "\n") -> bytes:
    return (eol.join(lines) + eol).encode("latin-1" if all(ord(c) < 256 for c in "".join(lines)) else "utf-8")


def mixed(lines: list[str]) -> bytes:
    ends = ["\r\n", "\n", "\r"]
    return "".join(line + ends[i % 3] for i, line in enumerate(lines)).encode()


def sub(lines: list[str], i: int, new: str) -> list[str]:
    """``lines`` with line ``i`` (0-based) replaced."""
    out = list(lines)
    out[i] = new
    return out


def text_format(fmt, ext, reader, lines, counts, cases, *, extra=None, names=None, generic=True, garbage=None):
    """The standard cases of a text format plus ``cases``: name -> (content bytes or lines, expected)."""
    if generic:
        add(fmt, "valid", ext, text(lines), reader, ok(**counts), extra=extra)
        add(fmt, "crlf", ext, text(lines, "\r\n"), reader, ok(**counts), extra=extra)
        add(fmt, "cr", ext, text(lines, "\r"), reader, ok(**counts), extra=extra)
        add(fmt, "mixed_eol", ext, mixed(lines), reader, ok(**counts), extra=extra)
        add(fmt, "empty", ext, b"", reader, err(line=1), extra=extra, names=names)
        add(fmt, "garbage", ext, GARBAGE, reader, garbage or err(line=1), extra=extra, names=names)
        add(fmt, "directory", ext, b"", reader, err(), kind="directory")
        add(fmt, "missing", ext, b"", reader, err(), kind="missing")
    for case, (content, expect, *flags) in cases.items():
        data = text(content) if isinstance(content, list) else content
        add(fmt, case, ext, data, reader, expect, extra=extra, names=names, huge="huge" in flags)


# --------------------------------------------------------------------------- Triangle


def triangle():
    node = ["# a unit square", "4 2 0 1", "1 0.0 0.0 1", "2 1.0 0.0 1", "3 1.0 1.0 1", "4 0.0 1.0 1"]
    text_format("triangle_node", ".node", "read_node", node, {"rows": 4}, {
        "truncated": (text(node)[:60], err(line=5)),
        "count_more": (sub(node, 1, "6 2 0 1"), err(line=6)),
        "count_fewer": (sub(node, 1, "3 2 0 1"), err(line=6)),
        "wrong_type": (sub(node, 4, "3 1.0 abc 1"), err(line=5)),
        "float_count": (sub(node, 1, "4.0 2 0 1"), err(line=2)),
        "nan": (sub(node, 4, "3 nan 1.0 1"), err(line=5)),
        "inf": (sub(node, 3, "2 1.0 -inf 1"), err(line=4)),
        "unicode": (sub(node, 4, "3 １.０ 1.0 1"), err(line=5)),
        "unicode_digits": (sub(node, 1, "٤ 2 0 1"), err(line=2)),
        "huge": (sub(node, 1, f"{HUGE} 2 0 1"), err(line=2), "huge"),
        "bad_ids": (sub(node, 4, "7 1.0 1.0 1"), err(line=5)),
        "negative_count": (sub(node, 1, "-4 2 0 1"), err(line=2)),
    })
    node_text = text(node)
    ele = ["2 3 0", "1 1 2 3", "2 1 3 4"]
    text_format("triangle_ele", ".ele", "read", ele, {"points": 4, "triangles": 2}, {
        "truncated": (text(ele)[:14], err(line=2)),
        "count_more": (sub(ele, 0, "3 3 0"), err(line=3)),
        "count_fewer": (sub(ele, 0, "1 3 0"), err(line=3)),
        "wrong_type": (sub(ele, 2, "2 1 x 4"), err(line=3)),
        "out_of_range": (sub(ele, 2, "2 1 3 5"), err(line=3)),
        "zero_based": (sub(ele, 1, "1 0 1 2"), err(line=2)),
        "negative": (sub(ele, 1, "1 -1 2 3"), err(line=2)),
        "repeated_vertex": (sub(ele, 1, "1 1 1 3"), err(line=2)),
        "unicode": (sub(ele, 1, "1 １ 2 3"), err(line=2)),
        "huge": (sub(ele, 0, f"{HUGE} 3 0"), err(line=1), "huge"),
        "index_overflow": (sub(ele, 1, "1 99999999999999999999 2 3"), err(line=2)),
    }, extra={".node": node_text})
    poly = ["4 2 0 0", "1 0 0", "2 1 0", "3 1 1", "4 0 1", "4 0", "1 1 2", "2 2 3", "3 3 4", "4 4 1", "0"]
    text_format("triangle_poly", ".poly", "read", poly, {"points": 4, "segments": 4}, {
        "truncated": (text(poly)[:50], err(line=9)),
        "count_more": (sub(poly, 5, "5 0"), err(line=11)),
        "wrong_type": (sub(poly, 7, "2 2 three"), err(line=8)),
        "nan": (sub(poly, 2, "2 nan 0"), err(line=3)),
        "out_of_range": (sub(poly, 8, "3 3 5"), err(line=9)),
        "zero_based": (sub(poly, 9, "4 4 0"), err(line=10)),
        "self_loop": (sub(poly, 9, "4 4 4"), err(line=10)),
        "huge": (sub(poly, 5, f"{HUGE} 0"), err(line=6), "huge"),
        "unicode": (sub(poly, 10, "০"), err(line=11)),
        "trailing": (poly + ["0", "junk"], err(line=13)),
    })
    edge = ["3 1", "1 1 2 1", "2 2 3 0", "3 3 1 1"]
    text_format("triangle_edge", ".edge", "read_edge", edge, {"rows": 3}, {
        "truncated": (text(edge)[:12], err(line=2)),
        "count_more": (sub(edge, 0, "4 1"), err(line=4)),
        "wrong_type": (sub(edge, 2, "2 2 3 zero"), err(line=3)),
        "negative": (sub(edge, 2, "2 -2 3 0"), err(line=3)),
        "huge": (sub(edge, 0, f"{HUGE} 1"), err(line=1), "huge"),
        "unicode": (sub(edge, 1, "1 1 2 ١"), err(line=2)),
    })
    area = ["2", "1 0.5", "2 -1"]
    text_format("triangle_area", ".area", "read_area", area, {"rows": 2}, {
        "truncated": (b"2\n1 0.5\n2", err(line=3)),
        "wrong_type": (sub(area, 1, "1 big"), err(line=2)),
        "nan": (sub(area, 1, "1 nan"), err(line=2)),
        "huge": (sub(area, 0, f"{HUGE}"), err(line=1), "huge"),
    })
    neigh = ["2 3", "1 2 -1 -1", "2 -1 1 -1"]
    text_format("triangle_neigh", ".neigh", "read_neigh", neigh, {"rows": 2}, {
        "truncated": (text(neigh)[:15], err(line=3)),
        "out_of_range": (sub(neigh, 1, "1 3 -1 -1"), err(line=2)),
        "wrong_type": (sub(neigh, 2, "2 -1 one -1"), err(line=3)),
        "huge": (sub(neigh, 0, f"{HUGE} 3"), err(line=1), "huge"),
    })
    # Triangle's -v output: BASE.v.node + BASE.v.edge, read by jaxmesh.optimal.read_voronoi
    vnode = text(["2 2 0 0", "1 0.0 0.0", "2 1.0 0.0"])
    vedge = ["3 0", "1 1 2", "2 1 -1 0.0 1.0", "3 2 -1 1.0 0.0"]
    text_format("voronoi", ".v.edge", "read_voronoi", vedge, {"points": 2, "edges": 3}, {
        "truncated": (text(vedge)[:20], err(line=3)),
        "count_more": (sub(vedge, 0, "4 0"), err(line=4)),
        "count_fewer": (sub(vedge, 0, "2 0"), err(line=4)),
        "wrong_type": (sub(vedge, 1, "1 one 2"), err(line=2)),
        "out_of_range": (sub(vedge, 1, "1 1 7"), err(line=2)),
        "zero_based": (sub(vedge, 1, "1 0 2"), err(line=2)),
        "nan_ray": (sub(vedge, 2, "2 1 -1 nan 1.0"), err(line=3)),
        "short_ray": (sub(vedge, 2, "2 1 -1"), err(line=3)),
        "huge": (sub(vedge, 0, f"{HUGE} 0"), err(line=1), "huge"),
        "unicode": (sub(vedge, 1, "1 ١ 2"), err(line=2)),
    }, extra={".v.node": vnode})
    # the .v.node half broken: the error names it
    add("voronoi", "bad_node", ".v.edge", text(vedge), "read_voronoi", err(line=3),
        extra={".v.node": text(["2 2 0 0", "1 0.0 0.0", "2 x 0.0"])}, names=".v.node")


# --------------------------------------------------------------------------- TetGen


def tetgen():
    node = ["4 3 0 0", "1 0 0 0", "2 1 0 0", "3 0 1 0", "4 0 0 1"]
    text_format("tetgen_node", ".node", "read_node3", node, {"rows": 4}, {
        "truncated": (text(node)[:30], err(line=4)),
        "count_more": (sub(node, 0, "5 3 0 0"), err(line=5)),
        "count_fewer": (sub(node, 0, "3 3 0 0"), err(line=5)),
        "wrong_type": (sub(node, 2, "2 1 0 zero"), err(line=3)),
        "nan": (sub(node, 3, "3 0 nan 0"), err(line=4)),
        "inf": (sub(node, 3, "3 0 inf 0"), err(line=4)),
        "unicode": (sub(node, 3, "3 0 ١ 0"), err(line=4)),
        "huge": (sub(node, 0, f"{HUGE} 3 0 0"), err(line=1), "huge"),
    })
    ele = ["1 4 0", "1 1 2 3 4"]
    text_format("tetgen_ele", ".ele", "read", ele, {"points": 4, "tets": 1}, {
        "truncated": (text(ele)[:12], err(line=2)),
        "count_more": (sub(ele, 0, "2 4 0"), err(line=2)),
        "wrong_type": (sub(ele, 1, "1 1 2 3 four"), err(line=2)),
        "out_of_range": (sub(ele, 1, "1 1 2 3 5"), err(line=2)),
        "zero_based": (sub(ele, 1, "1 0 1 2 3"), err(line=2)),
        "repeated_vertex": (sub(ele, 1, "1 1 2 2 4"), err(line=2)),
        "huge": (sub(ele, 0, f"{HUGE} 4 0"), err(line=1), "huge"),
    }, extra={".node": text(node)})
    face = ["4 0", "1 1 2 3", "2 1 2 4", "3 1 3 4", "4 2 3 4"]
    text_format("tetgen_face", ".face", "read_face", face, {"rows": 4}, {
        "truncated": (text(face)[:20], err(line=3)),
        "wrong_type": (sub(face, 2, "2 1 2 x"), err(line=3)),
        "negative": (sub(face, 2, "2 1 -2 4"), err(line=3)),
        "huge": (sub(face, 0, f"{HUGE} 0"), err(line=1), "huge"),
    })
    neigh = ["1 4", "1 -1 -1 -1 -1"]
    text_format("tetgen_neigh", ".neigh", "read_neigh3", neigh, {"rows": 1}, {
        "out_of_range": (sub(neigh, 1, "1 2 -1 -1 -1"), err(line=2)),
        "wrong_type": (sub(neigh, 1, "1 -1 -1 -1 none"), err(line=2)),
        "huge": (sub(neigh, 0, f"{HUGE} 4"), err(line=1), "huge"),
    })
    poly = node + ["4 0", "1", "3 1 2 3", "1", "3 1 2 4", "1", "3 1 3 4", "1", "3 2 3 4", "0", "0"]
    text_format("tetgen_poly", ".poly", "read", poly, {"points": 4, "facets": 4}, {
        "truncated": (text(poly)[:62], err(line=10)),
        "count_more": (sub(poly, 5, "5 0"), err(line=15)),
        "wrong_type": (sub(poly, 9, "3 1 two 4"), err(line=10)),
        "nan": (sub(poly, 2, "2 nan 0 0"), err(line=3)),
        "out_of_range": (sub(poly, 11, "3 1 3 9"), err(line=12)),
        "zero_based": (sub(poly, 13, "3 0 3 4"), err(line=14)),
        "polygon_count": (sub(poly, 7, "4 1 2 3"), err(line=8)),
        "huge": (sub(poly, 6, f"{HUGE}"), err(line=7), "huge"),
        "huge_facets": (sub(poly, 5, f"{HUGE} 0"), err(line=6), "huge"),
    })
    smesh = node + ["4 0", "3 1 2 3", "3 1 2 4", "3 1 3 4", "3 2 3 4", "0", "0"]
    text_format("tetgen_smesh", ".smesh", "read", smesh, {"points": 4, "facets": 4}, {
        "truncated": (text(smesh)[:52], err(line=7)),
        "count_more": (sub(smesh, 5, "5 0"), err(line=11)),
        "wrong_type": (sub(smesh, 7, "3 1 2 d"), err(line=8)),
        "out_of_range": (sub(smesh, 8, "3 1 3 5"), err(line=9)),
        "huge": (sub(smesh, 5, f"{HUGE} 0"), err(line=6), "huge"),
        "unicode": (sub(smesh, 6, "٣ 1 2 3"), err(line=7)),
    })


# --------------------------------------------------------------------------- PSLG formats


def pslg():
    earcut = ["[", "[[0,0],[10,0],[10,10],[0,10]],", "[[2,2],[4,2],[4,4]]", "]"]
    text_format("earcut", ".json", "read_pslg", earcut, {"points": 7, "segments": 7, "holes": 1}, {
        "truncated": (text(earcut)[:40], err(line=3)),
        "wrong_type": (sub(earcut, 2, '[[2,2],["4",2],[4,4]]'), err(line=3)),
        "nan": (sub(earcut, 2, "[[2,2],[NaN,2],[4,4]]"), err(line=3)),
        "inf": (sub(earcut, 1, "[[0,0],[10,0],[10,Infinity],[0,10]],"), err(line=2)),
        "not_rings": (sub(earcut, 2, "7"), err(line=3)),
        "short_point": (sub(earcut, 2, "[[2,2],[4],[4,4]]"), err(line=3)),
        "unicode": (sub(earcut, 2, "[[2,2],[４,2],[4,4]]"), err(line=3)),
        "bool": (sub(earcut, 1, "[[0,0],[10,true],[10,10],[0,10]],"), err(line=2)),
    })
    dat = ["0 0", "10 0", "10 10", "0 10", "HOLE", "2 2", "4 2", "4 4"]
    text_format("poly2tri", ".dat", "read_pslg", dat, {"points": 7, "segments": 7, "holes": 1}, {
        "truncated": (text(dat)[:-2], err(line=8)),
        "wrong_type": (sub(dat, 2, "10 ten"), err(line=3)),
        "nan": (sub(dat, 6, "4 nan"), err(line=7)),
        "inf": (sub(dat, 1, "inf 0"), err(line=2)),
        "unicode": (sub(dat, 1, "１0 0"), err(line=2)),
        "empty_hole": (dat + ["HOLE"], err(line=9)),
    })
    cdt = ["4 4", "0 0", "1 0", "1 1", "0 1", "0 1", "1 2", "2 3", "3 0"]
    text_format("cdt", ".txt", "read_pslg", cdt, {"points": 4, "segments": 4}, {
        "truncated": (text(cdt)[:-4], err(line=8)),
        "count_more": (sub(cdt, 0, "5 4"), err(line=9)),
        "count_fewer": (sub(cdt, 0, "4 3"), err(line=9)),
        "wrong_type": (sub(cdt, 2, "1 zero"), err(line=3)),
        "nan": (sub(cdt, 2, "nan 0"), err(line=3)),
        "inf": (sub(cdt, 3, "1 inf"), err(line=4)),
        "out_of_range": (sub(cdt, 7, "2 4"), err(line=8)),
        "negative": (sub(cdt, 7, "-2 3"), err(line=8)),
        "huge": (sub(cdt, 0, f"{HUGE} 4"), err(line=9), "huge"),
        "unicode": (sub(cdt, 5, "٠ 1"), err(line=6)),
    })


# --------------------------------------------------------------------------- STL, OBJ, OFF


TET_P = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]
TET_F = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]


def stl():
    lines = ["solid tet"]
    for f in TET_F:
        lines += ["facet normal 0 0 0", " outer loop"] + [f"  vertex {a} {b} {c}" for a, b, c in (TET_P[i] for i in f)]
        lines += [" endloop", "endfacet"]
    lines.append("endsolid tet")
    text_format("stl_ascii", ".stl", "read", lines, {"points": 4, "triangles": 4}, {
        "truncated": (text(lines)[:200], err(line=13)),
        "wrong_type": (sub(lines, 4, "  vertex 1.0 zero 0.0"), err(line=5)),
        "nan": (sub(lines, 4, "  vertex 1.0 nan 0.0"), err(line=5)),
        "inf": (sub(lines, 11, "  vertex inf 0.0 0.0"), err(line=12)),
        "four_vertices": (lines[:6] + ["  vertex 1 1 1"] + lines[6:], err(line=7)),
        "unicode": (sub(lines, 4, "  vertex 1.0 ０.0 0.0"), err(line=5)),
        "no_solid": (lines[1:], err(line=1)),
    }, garbage=err(offset=184))  # NUL bytes: binary, 200 bytes for 2924775983 facets
    rec = np.zeros(4, [("normal", "<f4", (3,)), ("vertices", "<f4", (3, 3)), ("attribute", "<u2")])
    rec["vertices"] = [[TET_P[i] for i in f] for f in TET_F]
    head = b"binary tet".ljust(80, b" ")
    good = head + struct.pack("<I", 4) + rec.tobytes()
    add("stl_binary", "valid", ".stl", good, "read", ok(points=4, triangles=4))
    add("stl_binary", "truncated", ".stl", good[:204], "read", err(offset=184))
    add("stl_binary", "header_only", ".stl", good[:50], "read", err(line=1))  # text: read as ASCII
    add("stl_binary", "count_more", ".stl", head + struct.pack("<I", 5) + rec.tobytes(), "read", err(offset=284))
    add("stl_binary", "count_fewer", ".stl", head + struct.pack("<I", 3) + rec.tobytes(), "read", err(offset=234))
    add("stl_binary", "huge", ".stl", head + struct.pack("<I", 4_000_000_000) + rec.tobytes(), "read",
        err(offset=284), huge=True)
    nan = rec.copy()
    nan["vertices"][1, 0, 0] = np.nan
    add("stl_binary", "nan", ".stl", head + struct.pack("<I", 4) + nan.tobytes(), "read", err(offset=84 + 50 + 12))
    inf = rec.copy()
    inf["vertices"][3, 2, 1] = -np.inf
    add("stl_binary", "inf", ".stl", head + struct.pack("<I", 4) + inf.tobytes(), "read", err(offset=84 + 150 + 40))
    add("stl_binary", "garbage", ".stl", GARBAGE, "read", err(offset=184))
    add("stl_binary", "solid_header", ".stl", b"solid".ljust(80, b" ") + struct.pack("<I", 4) + rec.tobytes(), "read",
        ok(points=4, triangles=4))


def obj():
    lines = ["# a tetrahedron", "v 0 0 0", "v 1 0 0", "v 0 1 0", "v 0 0 1", "f 1 3 2", "f 1 2 4", "f 1 4 3", "f 2 3 4"]
    text_format("obj", ".obj", "read", lines, {"points": 4, "triangles": 4}, {
        "truncated": (text(lines)[:-4], err(line=9)),
        "wrong_type": (sub(lines, 2, "v 1 zero 0"), err(line=3)),
        "nan": (sub(lines, 3, "v 0 nan 0"), err(line=4)),
        "inf": (sub(lines, 3, "v 0 1 -inf"), err(line=4)),
        "out_of_range": (sub(lines, 6, "f 1 2 9"), err(line=7)),
        "zero_based": (sub(lines, 5, "f 0 2 1"), err(line=6)),
        "negative": (sub(lines, 5, "f -9 2 1"), err(line=6)),
        "short_vertex": (sub(lines, 2, "v 1 0"), err(line=3)),
        "unicode": (sub(lines, 2, "v 1 ０ 0"), err(line=3)),
        "unicode_index": (sub(lines, 5, "f ١ 3 2"), err(line=6)),
        "relative": (lines[:5] + ["f -4 -2 -3", "f -4 -3 -1", "f -4 -1 -2", "f -3 -2 -1"], ok(points=4, triangles=4)),
    })


def off():
    lines = ["OFF", "4 4 6", "0 0 0", "1 0 0", "0 1 0", "0 0 1", "3 0 2 1", "3 0 1 3", "3 0 3 2", "3 1 2 3"]
    text_format("off", ".off", "read", lines, {"points": 4, "triangles": 4}, {
        "truncated": (text(lines)[:-8], err(line=9)),
        "count_more": (sub(lines, 1, "4 5 6"), err(line=10)),
        "count_fewer": (sub(lines, 1, "4 3 6"), err(line=10)),
        "wrong_type": (sub(lines, 3, "1 0 zero"), err(line=4)),
        "nan": (sub(lines, 4, "0 nan 0"), err(line=5)),
        "inf": (sub(lines, 4, "0 1 inf"), err(line=5)),
        "out_of_range": (sub(lines, 7, "3 0 1 4"), err(line=8)),
        "negative": (sub(lines, 7, "3 0 -1 3"), err(line=8)),
        "short_face": (sub(lines, 7, "3 0 1"), err(line=8)),
        "huge": (sub(lines, 1, f"{HUGE} 4 6"), err(line=10), "huge"),
        "unicode": (sub(lines, 1, "٤ 4 6"), err(line=2)),
        "float_count": (sub(lines, 1, "4.5 4 6"), err(line=2)),
    })


# --------------------------------------------------------------------------- PLY


def ply():
    head = ["ply", "format ascii 1.0", "element vertex 4", "property float x", "property float y", "property float z",
            "element face 4", "property list uchar int vertex_indices", "end_header"]
    body = ["0 0 0", "1 0 0", "0 1 0", "0 0 1", "3 0 2 1", "3 0 1 3", "3 0 3 2", "3 1 2 3"]
    lines = head + body
    text_format("ply_ascii", ".ply", "read", lines, {"points": 4, "triangles": 4}, {
        "truncated": (text(lines)[:-10], err(line=16)),
        "count_more": (sub(lines, 2, "element vertex 5"), err(line=14)),
        "count_fewer": (sub(lines, 6, "element face 3"), err(line=17)),
        "wrong_type": (sub(lines, 10, "1 zero 0"), err(line=11)),
        "nan": (sub(lines, 10, "1 nan 0"), err(line=11)),
        "inf": (sub(lines, 11, "inf 1 0"), err(line=12)),
        "out_of_range": (sub(lines, 14, "3 0 1 4"), err(line=15)),
        "negative": (sub(lines, 14, "3 0 -1 3"), err(line=15)),
        "huge": (sub(lines, 2, f"element vertex {HUGE}"), err(line=17), "huge"),
        "unicode": (sub(lines, 3, "property float ｘ"), err(line=3)),
        "unicode_value": (sub(lines, 10, "١ 0 0"), err(line=11)),
        "bad_type": (sub(lines, 3, "property quad x"), err(line=4)),
    })
    hb = "\n".join(["ply", "format binary_little_endian 1.0", "element vertex 4", "property float x", "property float y",
                    "property float z", "element face 4", "property list uchar int vertex_indices", "end_header"]) + "\n"
    verts = np.array(TET_P, "<f4")
    faces = b"".join(struct.pack("<B3i", 3, *f) for f in TET_F)
    hlen = len(hb)

    def binary(header=hb, v=verts, f=faces):
        return header.encode() + v.tobytes() + f

    add("ply_binary", "valid", ".ply", binary(), "read", ok(points=4, triangles=4))
    add("ply_binary", "crlf_header", ".ply", binary(hb.replace("\n", "\r\n")), "read", ok(points=4, triangles=4))
    add("ply_binary", "truncated", ".ply", binary()[: hlen + 48 + 13 * 2 + 5], "read", err(offset=hlen + 48 + 26))
    add("ply_binary", "count_fewer", ".ply", binary(hb.replace("face 4", "face 3")), "read",
        err(offset=hlen + 48 + 39))
    add("ply_binary", "huge", ".ply", binary(hb.replace("vertex 4", f"vertex {HUGE}")), "read",
        err(offset=hlen + len(str(HUGE)) - 1 + 96), huge=True)  # the records that fit end here
    add("ply_binary", "huge_list", ".ply", binary(f=faces[:13] + struct.pack("<B", 255) + faces[14:]), "read",
        err(offset=hlen + 48 + 13))
    v = verts.copy()
    v[2, 1] = np.nan
    add("ply_binary", "nan", ".ply", binary(v=v), "read", err(offset=hlen + 24))
    f = bytearray(faces)
    f[13 + 9 : 13 + 13] = struct.pack("<i", 9)
    add("ply_binary", "out_of_range", ".ply", binary(f=bytes(f)), "read", err(offset=hlen + 48 + 13))
    add("ply_binary", "garbage", ".ply", b"ply\n" + GARBAGE, "read", err(line=1))
    # read_points takes a PLY's vertices: a NaN point is dropped, a huge count refused before allocating
    add("ply_points", "valid", ".ply", binary(), "read_points", ok(rows=4))
    add("ply_points", "nan_dropped", ".ply", binary(v=v), "read_points", ok(rows=3))
    add("ply_points", "huge", ".ply", binary(hb.replace("vertex 4", f"vertex {HUGE}")), "read_points",
        err(offset=hlen + len(str(HUGE)) - 1 + 96), huge=True)
    add("ply_points", "huge_faces", ".ply", binary(hb.replace("face 4", f"face {HUGE}")), "read_points", err(line=7),
        huge=True)
    add("ply_points", "truncated", ".ply", binary()[: hlen + 30], "read_points", err(offset=hlen + 24))
    add("ply_points", "no_z", ".ply", text(head[:5] + head[6:] + ["0 0", "1 0", "0 1", "0 0"] + body[4:]), "read_points",
        err(line=3))
    add("ply_binary", "bad_format", ".ply", binary(hb.replace("binary_little_endian", "binary_middle_endian")), "read",
        err(line=2))


# --------------------------------------------------------------------------- meshio formats


def meshio_formats():
    vtk = ["# vtk DataFile Version 4.2", "tet", "ASCII", "DATASET UNSTRUCTURED_GRID", "POINTS 4 double",
           "0 0 0", "1 0 0", "0 1 0", "0 0 1", "CELLS 1 5", "4 0 1 2 3", "CELL_TYPES 1", "10"]
    text_format("vtk", ".vtk", "read", vtk, {"points": 4, "tets": 1}, {
        "truncated": (text(vtk)[:110], err(line=10)),
        "count_more": (sub(vtk, 4, "POINTS 5 double"), err(line=5)),
        "wrong_type": (sub(vtk, 6, "1 zero 0"), err(line=7)),
        "nan": (sub(vtk, 6, "1 nan 0"), err(line=7)),
        "out_of_range": (sub(vtk, 10, "4 0 1 2 9"), err(line=11)),
        "negative": (sub(vtk, 10, "4 0 1 -2 3"), err(line=11)),
        "huge": (sub(vtk, 4, f"POINTS {HUGE} double"), err(line=5), "huge"),
        "huge_cells": (sub(vtk, 9, f"CELLS {HUGE} 5"), err(line=10), "huge"),
        "unicode": (sub(vtk, 6, "１ 0 0"), err(line=7)),
    })
    vtu = ['<?xml version="1.0"?>', '<VTKFile type="UnstructuredGrid" version="0.1" byte_order="LittleEndian">',
           "<UnstructuredGrid>", '<Piece NumberOfPoints="4" NumberOfCells="1">', "<Points>",
           '<DataArray type="Float64" NumberOfComponents="3" format="ascii">', "0 0 0 1 0 0 0 1 0 0 0 1",
           "</DataArray>", "</Points>", "<Cells>", '<DataArray type="Int64" Name="connectivity" format="ascii">',
           "0 1 2 3", "</DataArray>", '<DataArray type="Int64" Name="offsets" format="ascii">', "4", "</DataArray>",
           '<DataArray type="UInt8" Name="types" format="ascii">', "10", "</DataArray>", "</Cells>", "</Piece>",
           "</UnstructuredGrid>", "</VTKFile>"]
    text_format("vtu", ".vtu", "read", vtu, {"points": 4, "tets": 1}, {
        "truncated": (text(vtu)[:300], err(line=11)),
        "wrong_type": (sub(vtu, 6, "0 0 0 1 zero 0 0 1 0 0 0 1"), err(line=7)),
        "nan": (sub(vtu, 6, "0 0 0 1 nan 0 0 1 0 0 0 1"), err(line=7)),
        "count_more": (sub(vtu, 3, '<Piece NumberOfPoints="5" NumberOfCells="1">'), err(line=7)),
        "out_of_range": (sub(vtu, 11, "0 1 2 7"), err(line=12)),
        "huge": (sub(vtu, 3, f'<Piece NumberOfPoints="{HUGE}" NumberOfCells="1">'), err(line=4), "huge"),
    })
    msh = ["$MeshFormat", "2.2 0 8", "$EndMeshFormat", "$Nodes", "4", "1 0 0 0", "2 1 0 0", "3 0 1 0", "4 0 0 1",
           "$EndNodes", "$Elements", "1", "1 4 2 0 0 1 2 3 4", "$EndElements"]
    text_format("gmsh", ".msh", "read", msh, {"points": 4, "tets": 1}, {
        "truncated": (text(msh)[:70], err(line=9)),
        "count_more": (sub(msh, 4, "5"), err(line=10)),
        "wrong_type": (sub(msh, 6, "2 1 zero 0"), err(line=7)),
        "nan": (sub(msh, 6, "2 1 nan 0"), err(line=7)),
        "out_of_range": (sub(msh, 12, "1 4 2 0 0 1 2 3 9"), err(line=13)),
        "huge": (sub(msh, 4, f"{HUGE}"), err(line=5), "huge"),
        "huge_elements": (sub(msh, 11, f"{HUGE}"), err(line=12), "huge"),
        "unicode": (sub(msh, 6, "2 １ 0 0"), err(line=7)),
        "bad_version": (sub(msh, 1, "9.9 0 8"), err(line=2)),
    })
    medit = ["MeshVersionFormatted 2", "Dimension 3", "Vertices", "4", "0 0 0 0", "1 0 0 0", "0 1 0 0", "0 0 1 0",
             "Tetrahedra", "1", "1 2 3 4 0", "End"]
    text_format("medit", ".mesh", "read", medit, {"points": 4, "tets": 1}, {
        "truncated": (text(medit)[:60], err(line=6)),
        "wrong_type": (sub(medit, 5, "1 zero 0 0"), err(line=6)),
        "nan": (sub(medit, 5, "1 nan 0 0"), err(line=6)),
        "out_of_range": (sub(medit, 10, "1 2 3 9 0"), err(line=11)),
        "zero_based": (sub(medit, 10, "0 1 2 3 0"), err(line=11)),
        "huge": (sub(medit, 3, f"{HUGE}"), err(line=4), "huge"),
        "unicode": (sub(medit, 5, "１ 0 0 0"), err(line=6)),
    })


# --------------------------------------------------------------------------- DXF


def dxf():
    def line(x0, y0, x1, y1):
        return ["0", "LINE", "8", "0", "10", x0, "20", y0, "11", x1, "21", y1]

    lines = ["0", "SECTION", "2", "ENTITIES"]
    lines += line("0.0", "0.0", "1.0", "0.0") + line("1.0", "0.0", "1.0", "1.0")
    lines += line("1.0", "1.0", "0.0", "1.0") + line("0.0", "1.0", "0.0", "0.0")
    lines += ["0", "ENDSEC", "0", "EOF"]
    # line 10 is the first LINE's 20 (y0) value, line 9 its group code
    text_format("dxf", ".dxf", "read_pslg", lines, {"points": 4, "segments": 4}, {
        "truncated": (text(lines)[:120], err(line=35)),
        "wrong_type": (sub(lines, 9, "zero"), err(line=14)),  # ezdxf's "near line"
        "bad_code": (sub(lines, 8, "twenty"), err(line=9)),
        "nan": (sub(lines, 9, "nan"), err(line=10)),
        "inf": (sub(lines, 21, "inf"), err(line=22)),
        "unicode": (sub(lines, 9, "０.0"), err(line=14)),
        "no_entities": (["0", "SECTION", "2", "ENTITIES", "0", "ENDSEC", "0", "EOF"], err(line=4)),
    })


# --------------------------------------------------------------------------- terrain


def _png(width, height, rows: bytes, ihdr_size=None) -> bytes:
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(rows, 9)) + chunk(b"IEND", b"")


def _tiff(rows, cols, values: np.ndarray, strip_offset=None, count=None) -> bytes:
    data = values.astype("<f4").tobytes()
    entries = [(256, 4, 1, cols), (257, 4, 1, rows), (258, 3, 1, 32), (259, 3, 1, 1), (262, 3, 1, 1),
               (273, 4, 1, strip_offset if strip_offset is not None else 8), (277, 3, 1, 1), (278, 4, 1, rows),
               (279, 4, 1, count if count is not None else len(data)), (339, 3, 1, 3)]
    ifd_at = 8 + len(data)
    ifd = struct.pack("<H", len(entries)) + b"".join(
        struct.pack("<HHI", tag, typ, n) + (struct.pack("<HH", v, 0) if typ == 3 else struct.pack("<I", v))
        for tag, typ, n, v in entries) + struct.pack("<I", 0)
    return b"II*\0" + struct.pack("<I", ifd_at) + data + ifd


def terrain():
    asc = ["ncols 3", "nrows 2", "xllcorner 0", "yllcorner 0", "cellsize 1", "NODATA_value -9999", "1 2 3", "4 5 6"]
    text_format("asc", ".asc", "read_heightfield", asc, {"shape": [2, 3]}, {
        "truncated": (text(asc)[:-3], err(line=8)),
        "count_more": (sub(asc, 1, "nrows 3"), err(line=8)),
        "count_fewer": (sub(asc, 1, "nrows 1"), err(line=8)),
        "wrong_type": (sub(asc, 7, "4 five 6"), err(line=8)),
        "inf": (sub(asc, 7, "4 inf 6"), err(line=8)),
        "nan_nodata": (sub(asc, 7, "4 nan 6"), ok(shape=[2, 3])),
        "bad_header": (sub(asc, 4, "cellsize big"), err(line=5)),
        "huge": (sub(sub(asc, 0, f"ncols {HUGE}"), 1, f"nrows {HUGE}"), err(line=8), "huge"),
        "unicode": (sub(asc, 7, "4 ５ 6"), err(line=8)),
    })
    xyz = ["# x y z", "0 0 0", "1 0 0", "0 1 0.5"]
    text_format("xyz", ".xyz", "read_points", xyz, {"rows": 3}, {
        "truncated": (text(xyz)[:-4], err(line=4)),
        "wrong_type": (sub(xyz, 2, "1 zero 0"), err(line=3)),
        "nan_dropped": (sub(xyz, 2, "1 nan 0"), ok(rows=2)),
        "unicode": (sub(xyz, 2, "1 ０ 0"), err(line=3)),
    })
    pcd = ["# .PCD v0.7", "VERSION 0.7", "FIELDS x y z", "SIZE 4 4 4", "TYPE F F F", "COUNT 1 1 1", "WIDTH 3",
           "HEIGHT 1", "VIEWPOINT 0 0 0 1 0 0 0", "POINTS 3", "DATA ascii", "0 0 0", "1 0 0", "0 1 0.5"]
    text_format("pcd_ascii", ".pcd", "read_points", pcd, {"rows": 3}, {
        "truncated": (text(pcd)[:-6], err(line=14)),
        "count_more": (sub(sub(pcd, 6, "WIDTH 4"), 9, "POINTS 4"), err(line=14)),
        "wrong_type": (sub(pcd, 12, "1 zero 0"), err(line=13)),
        "huge": (sub(sub(pcd, 6, f"WIDTH {HUGE}"), 9, f"POINTS {HUGE}"), err(line=14), "huge"),
        "bad_size": (sub(pcd, 3, "SIZE 4 4 3"), err(line=5)),
        "unicode": (sub(pcd, 12, "١ 0 0"), err(line=13)),
    })
    hb = "\n".join(pcd[:10]) + "\nDATA binary\n"
    body = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0.5]], "<f4").tobytes()
    add("pcd_binary", "valid", ".pcd", hb.encode() + body, "read_points", ok(rows=3))
    add("pcd_binary", "truncated", ".pcd", hb.encode() + body[:30], "read_points", err(offset=len(hb) + 24))
    hh = hb.replace("WIDTH 3", f"WIDTH {HUGE}").replace("POINTS 3", f"POINTS {HUGE}")
    add("pcd_binary", "huge", ".pcd", hh.encode() + body, "read_points", err(offset=len(hh) + 36), huge=True)
    add("pcd_binary", "garbage", ".pcd", GARBAGE, "read_points", err(line=1))
    comp = hb.replace("binary", "binary_compressed").encode()
    add("pcd_binary", "bad_lzf", ".pcd", comp + struct.pack("<II", 4, 36) + b"\x1f\x00\x00\x00", "read_points",
        err(offset=len(comp) + 8))
    # Terrain-RGB PNG (height field), 2 x 2
    rows = b"".join(b"\0" + bytes([1, 134, 160] * 2) for _ in range(2))
    png = _png(2, 2, rows)
    add("png", "valid", ".png", png, "read_heightfield", ok(shape=[2, 2]))
    add("png", "truncated", ".png", png[:45], "read_heightfield", err(offset=33))
    add("png", "garbage", ".png", GARBAGE, "read_heightfield", err(offset=0))
    add("png", "empty", ".png", b"", "read_heightfield", err(offset=0))
    add("png", "huge", ".png", _png(1_000_000, 1_000_000, rows), "read_heightfield", err(offset=16), huge=True)
    bad_crc = bytearray(png)
    bad_crc[29] ^= 0xFF  # the IHDR chunk's CRC
    add("png", "bad_crc", ".png", bytes(bad_crc), "read_heightfield", err(offset=8))
    add("png", "missing", ".png", b"", "read_heightfield", err(), kind="missing")
    # GeoTIFF float32 strip, 2 x 3
    h = np.arange(6, dtype=np.float64).reshape(2, 3)
    tif = _tiff(2, 3, h)
    add("tiff", "valid", ".tif", tif, "read_heightfield", ok(shape=[2, 3]))
    add("tiff", "truncated", ".tif", tif[:20], "read_heightfield", err(offset=4))
    add("tiff", "strip_past_end", ".tif", _tiff(2, 3, h, strip_offset=4000), "read_heightfield", err(offset=4000))
    add("tiff", "huge", ".tif", _tiff(1_000_000, 1_000_000, h), "read_heightfield", err(offset=8), huge=True)
    add("tiff", "garbage", ".tif", GARBAGE, "read_heightfield", err(offset=0))
    add("tiff", "empty", ".tif", b"", "read_heightfield", err(offset=0))
    infh = h.copy()
    infh[1, 1] = np.inf
    add("tiff", "inf", ".tif", _tiff(2, 3, infh), "read_heightfield", err(offset=8 + 4 * 4))
    # .npy
    buf = io.BytesIO()
    np.save(buf, h)
    npy = buf.getvalue()
    data_at = len(npy) - h.nbytes
    add("npy", "valid", ".npy", npy, "read_heightfield", ok(shape=[2, 3]))
    add("npy", "truncated", ".npy", npy[:-10], "read_heightfield", err(offset=data_at))
    add("npy", "garbage", ".npy", GARBAGE, "read_heightfield", err(offset=0))
    add("npy", "empty", ".npy", b"", "read_heightfield", err(offset=0))
    head = npy[:data_at].decode("latin-1").replace("(2, 3), }", f"({HUGE}, 3), }}")
    big = _npy_header(head) + npy[data_at:]
    add("npy", "huge", ".npy", big, "read_heightfield", err(offset=len(big) - h.nbytes), huge=True)
    obj_head = npy[:data_at].decode("latin-1").replace("'<f8'", "'|O'")
    add("npy", "object", ".npy", _npy_header(obj_head) + npy[data_at:], "read_heightfield", err(offset=8))
    buf = io.BytesIO()
    np.save(buf, np.arange(9.0).reshape(3, 3))
    add("npy_points", "valid", ".npy", buf.getvalue(), "read_points", ok(rows=3))
    square = io.BytesIO()
    np.save(square, np.zeros((2, 2)))
    add("npy_points", "wrong_shape", ".npy", square.getvalue(), "read_points", err(offset=8))
    add("npy_points", "truncated", ".npy", buf.getvalue()[:-8], "read_points", err(offset=len(buf.getvalue()) - 72))
    add("npy_points", "garbage", ".npy", GARBAGE, "read_points", err(offset=0))
    add("npy_points", "missing", ".npy", b"", "read_points", err(), kind="missing")
    inf = h.copy()
    inf[0, 2] = np.inf
    buf = io.BytesIO()
    np.save(buf, inf)
    add("npy", "inf", ".npy", buf.getvalue(), "read_heightfield", err(offset=data_at + 16))


def _npy_header(head: str) -> bytes:
    """A version 1.0 .npy header from ``head`` (the magic, length and dict text), re-padded to 64 bytes."""
    d = head[10:].strip()
    pad = (-(10 + len(d) + 1)) % 64
    d = d + " " * pad + "\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(d)) + d.encode("latin-1")


def build():
    for part in (triangle, tetgen, pslg, stl, obj, off, ply, meshio_formats, dxf, terrain):
        part()


def write(root: Path = HERE) -> None:
    """(Re)write the corpus under ``root``: the format folders and expected.json."""
    build()
    for d in root.iterdir():
        if d.is_dir() and d.name != "__pycache__":
            shutil.rmtree(d)
    for rel, data in sorted(FILES.items()):
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data)
    (root / "expected.json").write_text("[\n" + ",\n".join(json.dumps(c) for c in CASES) + "\n]\n", encoding="ascii")


if __name__ == "__main__":
    write(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE)
