"""The fast path of :mod:`jaxmesh.io._meshio_check`: whole sections parsed by NumPy, no line numbers.

Each function returns True when the file's points and cells are sound (then the line-by-line walk is skipped) and
False when anything is off or not understood here (then the walk runs and names the line). Sections are found by
their keyword lines (VTK and MEDIT keywords, Gmsh ``$Section`` lines begin a line) and parsed with
``np.fromstring(..., sep=" ")``, which stops (with a warning, taken as failure) at the first token that is not a
number.
"""

from __future__ import annotations

import re
import warnings

import numpy as np

__all__ = ["fast_ok"]

_VTK_KEY = re.compile(r"^[ \t]*([A-Z][A-Z_]*)\b([^\n]*)$", re.M)
_GMSH_KEY = re.compile(r"^[ \t]*(\$\w+)[ \t]*$", re.M)
_MEDIT_KEY = re.compile(r"^[ \t]*([A-Za-z]\w*)\b([^\n]*)$", re.M)


def fast_ok(fmt: str, text: str, size: int) -> bool:
    if "\r" in text:
        text = text.replace("\r\n", "\n").replace("\r", "\n")
    try:
        return {"vtk": _vtk, "gmsh": _gmsh, "medit": _medit}[fmt](text, size) if fmt != "vtu" else False
    except (ValueError, IndexError, OverflowError):
        return False


def _numbers(body: str):
    """Every whitespace-separated number of ``body`` as float64, or None if one is not a number."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            return np.fromstring(body, sep=" ")
        except (ValueError, DeprecationWarning):
            return None


def _integral(a) -> bool:
    return a is not None and bool(np.isfinite(a).all() and (a == np.round(a)).all())


def _sections(pattern, text: str):
    """``(word, rest of its line, body)`` for each keyword line, the body running to the next keyword line."""
    found = list(pattern.finditer(text))
    for k, m in enumerate(found):
        end = found[k + 1].start() if k + 1 < len(found) else len(text)
        yield m.group(1), (m.group(2) if m.lastindex and m.lastindex > 1 else ""), text[m.end() : end]


def _vtk(text: str, size: int) -> bool:
    from ._meshio_check import _VTK_OTHER, _VTK_TYPES

    lines = text.split("\n", 3)
    if len(lines) < 4 or lines[2].strip().upper() != "ASCII" or not re.match(r"# vtk DataFile Version \d", lines[0]):
        return False
    n_points, counts, seen = None, None, set()
    for word, rest, body in _sections(_VTK_KEY, lines[3]):
        f = rest.split()
        if word == "DATASET":
            if f[:1] != ["UNSTRUCTURED_GRID"] and f[:1] not in (["STRUCTURED_POINTS"], ["STRUCTURED_GRID"], ["RECTILINEAR_GRID"]):
                return False
        elif word == "POINTS":
            n = int(f[0])
            a = _numbers(body)
            if len(f) != 2 or f[1] not in _VTK_TYPES or n > size or a is None or a.size != 3 * n or not np.isfinite(a).all():
                return False
            n_points = n
        elif word in ("CELLS", "POLYGONS", "LINES", "VERTICES", "TRIANGLE_STRIPS"):
            n, total = int(f[0]), int(f[1])
            if n > size or total > size:
                return False
            if not body.strip():  # VTK 5: OFFSETS (n values) and CONNECTIVITY (total values) follow
                counts = (n, total)
                continue
            a = _numbers(body)
            if not _integral(a) or a.size != total or not _cells(a.astype(np.int64), n, n_points):
                return False
        elif word in ("OFFSETS", "CONNECTIVITY"):
            a = _numbers(body)
            want = counts[0] if word == "OFFSETS" else counts[1]
            if counts is None or not _integral(a) or a.size != want:
                return False
            if word == "OFFSETS" and (a.size and (a[0] != 0 or (np.diff(a) < 0).any() or a[-1] != counts[1])):
                return False
            if word == "CONNECTIVITY" and a.size and (a.min() < 0 or n_points is None or a.max() >= n_points):
                return False
        elif word == "CELL_TYPES":
            a = _numbers(body)
            if not _integral(a) or a.size != int(f[0]) or (a.size and (a.min() < 0 or a.max() > 255)):
                return False
        elif word in ("POINT_DATA", "CELL_DATA", "FIELD", "METADATA"):
            return "CELL_TYPES" in seen and (word == "METADATA" or int(f[0]) <= size)
        elif word not in _VTK_OTHER:
            return False
        seen.add(word)
    return "CELL_TYPES" in seen


def _cells(a: np.ndarray, n: int, n_points) -> bool:
    """A VTK cell list ``k i1 .. ik ...`` (uniform sizes fast, mixed walked) with n cells, indices in range."""
    from ._meshio_check import _uniform_cells

    if _uniform_cells(a, n, n_points):
        return True
    i, cells, hi = 0, 0, n_points if n_points is not None else 2**63 - 1
    while i < len(a) and cells <= n:
        k = int(a[i])
        if k < 0 or i + 1 + k > len(a) or (k and (a[i + 1 : i + 1 + k].min() < 0 or a[i + 1 : i + 1 + k].max() >= hi)):
            return False
        i, cells = i + 1 + k, cells + 1
    return cells == n and i == len(a)


def _gmsh(text: str, size: int) -> bool:
    from ._meshio_check import _GMSH_NODE_COUNT

    ids, version = None, None
    for word, _, body in _sections(_GMSH_KEY, text):
        if word == "$MeshFormat":
            f = body.split()
            if len(f) != 3 or f[0] not in ("2", "2.0", "2.1", "2.2") or f[1] != "0":
                return False
            version = f[0]
        elif word in ("$Nodes", "$Elements"):
            head, _, rows = body.lstrip("\n").partition("\n")
            counts = head.split()
            if version is None or len(counts) != 1 or int(counts[0]) > size:
                return False
            n = int(counts[0])
            a = _numbers(rows)
            if not _integral(a) and word == "$Elements" or a is None:
                return False
            if word == "$Nodes":
                if a.size != 4 * n or not np.isfinite(a).all():
                    return False
                a = a.reshape(n, 4)
                if n and (a[:, 0].min() < 1 or not _integral(a[:, 0])):
                    return False
                ids = np.unique(a[:, 0].astype(np.int64))
            else:
                first = rows.split("\n", 1)[0].split()
                w = len(first)
                if n == 0:
                    continue
                if w < 3 or a.size != n * w or ids is None:
                    return False
                e = a.reshape(n, w).astype(np.int64)
                if (e[:, 1:3] < 0).any() or (e[:, 1] >= 32).any() or (e[:, 2] != e[0, 2]).any():
                    return False
                nodes = _GMSH_NODE_COUNT[e[:, 1]]
                t = int(e[0, 2])
                if (nodes < 0).any() or (3 + t + nodes != w).any() or not np.isin(e[:, 3 + t :], ids).all():
                    return False
        elif word not in ("$EndMeshFormat", "$EndNodes", "$EndElements"):
            return False  # other sections: the walk checks they are closed
    return version is not None and ids is not None


def _medit(text: str, size: int) -> bool:
    from ._meshio_check import _MEDIT_CELLS, _MEDIT_KEYWORDS

    dim, n_vertices, seen = 3, None, False
    for word, rest, body in _sections(_MEDIT_KEY, text):
        key = word.lower()
        if not seen and key != "meshversionformatted":
            return False
        seen = True
        a = _numbers(rest + "\n" + body)
        if key == "end":
            return True
        if key == "meshversionformatted":
            if a is None or a.size != 1 or a[0] not in (1, 2, 3, 4):
                return False
        elif key == "dimension":
            if a is None or a.size != 1 or a[0] not in (2, 3):
                return False
            dim = int(a[0])
        elif key == "vertices" or key in _MEDIT_CELLS:
            if a is None or a.size < 1 or not _integral(a[:1]) or a[0] > size:
                return False
            n = int(a[0])
            width = dim + 1 if key == "vertices" else _MEDIT_CELLS[key] + 1
            if a.size != 1 + n * width or not np.isfinite(a).all():
                return False
            rows = a[1:].reshape(n, width)
            if not _integral(rows[:, -1]):
                return False
            if key == "vertices":
                n_vertices = n
            else:
                hi = n_vertices if n_vertices is not None else 2**62
                if not _integral(rows) or (n and (rows[:, :-1].min() < 1 or rows[:, :-1].max() > hi)):
                    return False
        elif key not in _MEDIT_KEYWORDS:
            return False
        else:
            return True  # a keyword not read here: left to meshio
    return seen
