"""Height fields and scan point clouds: the input side of Deb's scan-to-mesh pipeline.

Deb, *GA optimization of reverse-engineering meshes*, chapter 3.1, starts from
scanner output "in matrix form" (a regular grid of heights) and from point
sets; this module reads both.

:class:`HeightField` holds ``heights (rows, cols) float64`` with NaN at NODATA
cells, a grid ``spacing`` and the ``source`` file. Sample ``H[r, c]`` is the
point ``(c * spacing, r * spacing, H[r, c])``, rows as stored in the file, row 0
first (for north-up rasters such as ESRI grids and GeoTIFFs, ``y`` therefore
grows southward; the georeferenced origin is not kept).

:func:`read_heightfield` (by extension, case-insensitive):

- ``.asc`` ESRI ASCII grid: header ``ncols``, ``nrows``, ``xllcorner`` or
  ``xllcenter``, ``yllcorner`` or ``yllcenter``, ``cellsize`` and an optional
  ``NODATA_value`` (keys case-insensitive, any order), then ``nrows * ncols``
  values, north row first (line breaks between values are not significant).
  ``spacing`` is ``cellsize``; cells equal to ``NODATA_value`` become NaN.
- ``.png`` Mapbox Terrain-RGB, 8-bit RGB or RGBA:
  ``height = -10000 + (R * 65536 + G * 256 + B) / 10`` metres (computed as
  ``code / 10``, the correctly rounded value); alpha 0 marks NODATA. Spacing 1.
- ``.tif`` / ``.tiff`` single-band GeoTIFF: the tags are parsed by Pillow; an
  uncompressed strip image (float32, float64 or integer samples, either byte
  order) is read straight from the strips, anything else (compressed, tiled) is
  decoded by Pillow, which must give mode ``"F"``. The ``GDAL_NODATA`` tag
  (42113, ASCII) marks NODATA; ``spacing`` is the x scale of
  ``ModelPixelScaleTag`` (33550) when present, else 1.
- ``.pcd`` organised cloud (``HEIGHT > 1``): the depth image ``z`` as a
  ``(HEIGHT, WIDTH)`` height field, NaN where ``x``, ``y`` or ``z`` is not
  finite; spacing 1.
- ``.npy``: a 2D array (NaN = NODATA).

:func:`read_points` reads scan clouds as ``(n, 3) float64`` in file order,
dropping points with a NaN or infinite coordinate: ``.xyz`` (rows ``x y z
...``, extra columns ignored, ``#`` starts a comment, commas count as
whitespace), ``.pcd`` (``DATA ascii``, ``binary`` and ``binary_compressed``),
``.ply`` (the ``vertex`` element's ``x y z``; faces, if any, are ignored) and
``.npy`` (an ``(n, 3)`` array).

PCD (Point Cloud Library): a text header of ``VERSION``, ``FIELDS``, ``SIZE``,
``TYPE`` (``I``/``U``/``F``), ``COUNT`` (optional, default 1), ``WIDTH``,
``HEIGHT``, ``VIEWPOINT``, ``POINTS``, ``DATA``. ``ascii`` values are read
as the text gives them (float64, not rounded to the declared ``SIZE``); ``binary`` stores the records
array-of-structures, little-endian; ``binary_compressed`` stores a ``uint32``
compressed size, a ``uint32`` uncompressed size and an LZF block (see
:func:`lzf_decompress`) that holds the fields structure-of-arrays: all of field
0, then all of field 1, ...

Every reader raises :class:`~jaxmesh.MeshError` naming the file, and the line
for a malformed text header or record.
"""

from __future__ import annotations

import io
import os
import re
from typing import NamedTuple

import numpy as np

from ..errors import MeshError
from ._common import fail, read_bytes, reading
from ._raster import check_png, load_npy
from .ply import read_ply_elements

__all__ = ["HeightField", "as_heightfield", "read_heightfield", "read_points", "lzf_decompress"]


# --------------------------------------------------------------------------- HeightField


class HeightField(NamedTuple):
    """A regular grid of heights.

    heights: (rows, cols) float64, NaN at NODATA cells. spacing: the grid step,
    the same along rows and columns. source: the file it was read from, if any.
    Sample ``heights[r, c]`` is the point ``(c * spacing, r * spacing, heights[r, c])``.
    Build it with :func:`as_heightfield` (which validates and copies); the
    readers return read-only ``heights``.
    """

    heights: np.ndarray
    spacing: float = 1.0
    source: str | None = None

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)``."""
        return self.heights.shape

    @property
    def valid(self) -> np.ndarray:
        """``(rows, cols) bool``: True where the height is known (not NODATA)."""
        return ~np.isnan(self.heights)

    def indices(self) -> np.ndarray:
        """``(k,) int64`` flat indices ``r * cols + c`` of the valid samples, ascending (row-major)."""
        return np.flatnonzero(self.valid).astype(np.int64)

    def points(self) -> np.ndarray:
        """``(k, 3) float64``: the valid samples ``(c * s, r * s, H[r, c])`` in row-major order."""
        r, c = np.nonzero(self.valid)
        s = float(self.spacing)
        return np.column_stack([c * s, r * s, self.heights[r, c]]).astype(np.float64)


def as_heightfield(data, spacing=None) -> HeightField:
    """Validate ``data`` (a :class:`HeightField` or a 2D array, NaN = NODATA) and return a new HeightField.

    spacing: overrides the HeightField's own spacing; for an array the default is 1.
    The heights are copied into a read-only float64 array (the input is never
    changed). Raises ``MeshError`` unless the array is 2D, real, at least 2 x 2,
    finite or NaN, with at least 3 valid samples, and ``spacing`` is finite and > 0.
    """
    source = None
    if isinstance(data, HeightField):
        heights, source = data.heights, data.source
        if spacing is None:
            spacing = data.spacing
    else:
        heights = data
    if spacing is None:
        spacing = 1.0
    a = np.asarray(heights)
    if a.dtype == object or a.dtype == np.bool_ or not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
        raise MeshError(f"heights must hold real numbers, got dtype {a.dtype}")
    if a.ndim != 2:
        raise MeshError(f"heights must be a 2D (rows, cols) array, got shape {a.shape}")
    if a.shape[0] < 2 or a.shape[1] < 2:
        raise MeshError(f"heights must be at least 2 x 2, got shape {a.shape}")
    a = np.array(a, dtype=np.float64, copy=True)
    inf = np.isinf(a)
    if inf.any():
        r, c = np.argwhere(inf)[0]
        raise MeshError(f"heights[{r}, {c}] is {a[r, c]} (heights must be finite, or NaN for NODATA)")
    try:
        s = float(spacing)
    except (TypeError, ValueError):
        raise MeshError(f"spacing must be a number, got {spacing!r}") from None
    if not (np.isfinite(s) and s > 0):
        raise MeshError(f"spacing must be finite and > 0, got {spacing!r}")
    k = int(np.count_nonzero(~np.isnan(a)))
    if k < 3:
        raise MeshError(f"a height field needs at least 3 valid samples, got {k} of {a.size}")
    a.flags.writeable = False
    return HeightField(a, s, None if source is None else str(source))


def read_heightfield(path, *, spacing=None) -> HeightField:
    """Read a height field by extension (``.asc``, ``.png``, ``.tif``/``.tiff``, ``.pcd``, ``.npy``).

    spacing: overrides the spacing the file gives (see the module docstring).
    Returns a :class:`HeightField` whose ``source`` is ``path``.
    """
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower()
    readers = {".asc": _asc, ".png": _terrain_rgb, ".tif": _geotiff, ".tiff": _geotiff, ".pcd": _pcd_grid, ".npy": _npy_grid}
    if ext not in readers:
        raise MeshError(f"unknown height-field extension {ext!r} (known: {', '.join(sorted(readers))})", path=path)
    with reading(path, f"height field ({ext})"):
        heights, file_spacing = readers[ext](path)
        hf = as_heightfield(heights, spacing=file_spacing if spacing is None else spacing)
    return hf._replace(source=path)


def read_points(path) -> np.ndarray:
    """Read a scan point cloud as ``(n, 3) float64`` by extension (``.xyz``, ``.pcd``, ``.ply``, ``.npy``).

    Points are in file order; those with a NaN or infinite coordinate are dropped.
    """
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower()
    readers = {".xyz": _xyz, ".pcd": _pcd_points, ".ply": _ply_points, ".npy": _npy_points}
    if ext not in readers:
        raise MeshError(f"unknown point-cloud extension {ext!r} (known: {', '.join(sorted(readers))})", path=path)
    with reading(path, f"point cloud ({ext})"):
        p = np.asarray(readers[ext](path), dtype=np.float64).reshape(-1, 3)
        return np.ascontiguousarray(p[np.isfinite(p).all(axis=1)])


def _floats(values, located) -> np.ndarray:
    """``values`` (nested lists of number strings) as float64; if one is not a number, a ``MeshError``
    naming the first such token and its line, found in ``located``: ``(line, tokens)`` pairs."""
    try:
        return np.array(values, dtype=np.float64)
    except ValueError:
        for lineno, tok in located:
            for t in tok:
                try:
                    float(t)
                except ValueError:
                    raise fail(f"{t!r} is not a number", lineno) from None
        raise


# --------------------------------------------------------------------------- ESRI ASCII grid

_ASC_KEYS = ("ncols", "nrows", "xllcorner", "xllcenter", "yllcorner", "yllcenter", "cellsize", "nodata_value")


def _asc(path):
    lines = read_bytes(path).decode("latin-1").splitlines()
    header: dict[str, tuple[float, int]] = {}
    body = len(lines)
    for lineno, raw in enumerate(lines, 1):
        tok = raw.split()
        if not tok:
            continue
        key = tok[0].lower()
        if not key[0].isalpha() or key in ("nan", "inf", "infinity"):
            body = lineno - 1
            break
        if key not in _ASC_KEYS:
            raise fail(f"unknown ESRI ASCII grid header keyword {tok[0]!r}", lineno)
        if key in header:
            raise fail(f"header keyword {tok[0]!r} given twice (first on line {header[key][1]})", lineno)
        if len(tok) != 2:
            raise fail(f"expected '{tok[0]} VALUE', got {raw.strip()!r}", lineno)
        try:
            header[key] = (float(tok[1]), lineno)
        except ValueError:
            raise fail(f"{tok[1]!r} is not a number in {raw.strip()!r}", lineno) from None
    for group in (("ncols",), ("nrows",), ("xllcorner", "xllcenter"), ("yllcorner", "yllcenter"), ("cellsize",)):
        given = [k for k in group if k in header]
        if not given:
            raise fail(f"ESRI ASCII grid header has no {' or '.join(group)}", max(body, 1))
        if len(given) > 1:
            raise fail(f"ESRI ASCII grid header gives both {given[0]} and {given[1]}", header[given[1]][1])
    shape = []
    for key in ("nrows", "ncols"):
        v, lineno = header[key]
        if not (v.is_integer() and v >= 1):
            raise fail(f"{key} must be a positive integer, got {v!r}", lineno)
        shape.append(int(v))
    nrows, ncols = shape
    cellsize, lineno = header["cellsize"]
    if not (np.isfinite(cellsize) and cellsize > 0):
        raise fail(f"cellsize must be finite and > 0, got {cellsize!r}", lineno)
    tokens = [(lineno, line.split()) for lineno, line in enumerate(lines[body:], body + 1)]
    flat = [t for _, tok in tokens for t in tok]
    want = nrows * ncols
    if len(flat) != want:
        seen, last = 0, body
        for lineno, tok in tokens:
            if tok:
                last = lineno
            if seen + len(tok) > want:
                raise fail(f"more than nrows * ncols = {nrows} * {ncols} = {want} values (value {want} is here)", lineno)
            seen += len(tok)
        raise fail(f"the grid has {len(flat)} values, the header announces nrows * ncols = {nrows} * {ncols} = {want}", last)
    values = _floats(flat, tokens)
    inf = np.flatnonzero(np.isinf(values))
    if len(inf):
        ends = np.cumsum([len(tok) for _, tok in tokens])
        raise fail(f"value {int(inf[0])} is {values[inf[0]]} (NaN or NODATA_value marks a missing cell)",
                   tokens[int(np.searchsorted(ends, inf[0], side="right"))][0])
    heights = values.reshape(nrows, ncols)
    if "nodata_value" in header:
        heights[heights == header["nodata_value"][0]] = np.nan
    return heights, cellsize


# --------------------------------------------------------------------------- Terrain-RGB PNG


def _terrain_rgb(path):
    from PIL import Image

    data = read_bytes(path)
    check_png(data)
    with Image.open(io.BytesIO(data)) as im:
        if im.mode not in ("RGB", "RGBA"):
            raise fail(f"a Terrain-RGB PNG must be 8-bit RGB or RGBA, got Pillow mode {im.mode!r}")
        px = np.asarray(im)
    rgb = px[..., :3].astype(np.int64)
    code = (rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2]
    heights = code / 10.0 - 10000.0
    if px.shape[-1] == 4:
        heights[px[..., 3] == 0] = np.nan
    return heights, 1.0


# --------------------------------------------------------------------------- GeoTIFF

_TIFF_SAMPLE = {1: "u", 2: "i", 3: "f"}  # SampleFormat tag (339) -> numpy kind


def _geotiff(path):
    from PIL import TiffImagePlugin

    data = read_bytes(path)
    if len(data) < 8 or data[:4] not in (b"II*\0", b"MM\0*"):
        raise fail("not a classic TIFF file (expected 'II*\\0' or 'MM\\0*'; BigTIFF is not read)", offset=0)
    endian = "<" if data[:2] == b"II" else ">"
    ifd = TiffImagePlugin.ImageFileDirectory_v2(data[:8])
    at = int(np.frombuffer(data, endian + "u4", 1, 4)[0])
    n_tags = int(np.frombuffer(data, endian + "u2", 1, at)[0]) if at + 2 <= len(data) else -1
    if n_tags < 0 or at + 2 + 12 * n_tags > len(data):
        raise fail(f"the first image directory (at byte {at}) runs past the end of the file ({len(data)} bytes)", offset=4)
    try:
        f = io.BytesIO(data)
        f.seek(at)
        ifd.load(f)
        tags = dict(ifd)
    except Exception as e:  # noqa: BLE001  (Pillow's parser on a damaged directory)
        raise fail(f"cannot read the image directory: {type(e).__name__}: {e}", offset=at) from None
    cols, rows = _tag1(tags, 256), _tag1(tags, 257)
    if cols is None or rows is None:
        raise fail("TIFF has no ImageWidth/ImageLength tags", offset=at)
    if (_tag1(tags, 277) or 1) != 1:
        raise fail(f"a height-field TIFF must have one band, this one has SamplesPerPixel = {_tag1(tags, 277)}",
                   offset=at)
    bits = _tag1(tags, 258) or 1
    kind = _TIFF_SAMPLE.get(_tag1(tags, 339) or 1)
    simple = (
        (_tag1(tags, 259) or 1) == 1 and 273 in tags and 279 in tags and 322 not in tags
        and kind is not None and bits in (8, 16, 32, 64) and not (kind == "f" and bits < 32)
    )  # fmt: skip
    if simple:
        dtype = np.dtype(endian + kind + str(bits // 8))
        offsets, counts = _tag_list(tags, 273), _tag_list(tags, 279)
        if len(offsets) != len(counts):
            raise fail(f"TIFF has {len(offsets)} strip offsets but {len(counts)} strip byte counts", offset=at)
        for o, n in zip(offsets, counts):
            if o + n > len(data):
                raise fail(f"TIFF strip of {n} bytes runs past the end of the file ({len(data)} bytes)", offset=o)
        raw = b"".join(data[o : o + n] for o, n in zip(offsets, counts))
        need = rows * cols * dtype.itemsize
        if len(raw) < need:
            raise fail(f"TIFF strips hold {len(raw)} bytes, a {rows} x {cols} {dtype.name} image needs {need}",
                       offset=offsets[0] if offsets else at)
        heights = np.frombuffer(raw, dtype, rows * cols).reshape(rows, cols).astype(np.float64)
        inf = np.flatnonzero(np.isinf(heights.ravel()))
        if len(inf):
            byte = int(inf[0]) * dtype.itemsize  # in the strips, joined: find the strip that holds it
            ends = np.cumsum(counts)
            k = int(np.searchsorted(ends, byte, side="right"))
            raise fail(f"sample {int(inf[0])} is {heights.ravel()[inf[0]]} (heights must be finite, or NODATA)",
                       offset=offsets[k] + byte - (int(ends[k - 1]) if k else 0))
    else:
        from PIL import Image

        try:
            with Image.open(io.BytesIO(data)) as im:
                mode = im.mode
                heights = np.asarray(im, dtype=np.float64).copy() if mode == "F" else None
        except Exception as e:  # noqa: BLE001  (Pillow on damaged tags or strips)
            raise fail(f"Pillow cannot decode the image: {type(e).__name__}: {e}", offset=at) from None
        if heights is None:
            raise fail(f"cannot read this TIFF's samples: Pillow gives mode {mode!r}, a float height field needs 'F' "
                       f"(tags of the image directory here)", offset=at)
    if 42113 in tags:
        text = str(tags[42113]).strip().strip("\0").strip()
        try:
            nodata = float(text)
        except ValueError:
            raise fail(f"GDAL_NODATA tag (42113) is {text!r}, not a number", offset=at) from None
        if not np.isnan(nodata):
            # compare in the file's precision: a float32 file stores the value rounded to float32
            float32_samples = not simple or (kind == "f" and bits == 32)
            stored = float(np.float32(nodata)) if float32_samples else nodata
            heights[heights == stored] = np.nan
    spacing = 1.0
    if 33550 in tags:
        scale = _tag_list(tags, 33550, float)
        if scale:
            spacing = scale[0]
    return heights, spacing


def _tag1(tags, key):
    v = tags.get(key)
    if isinstance(v, tuple):
        v = v[0] if v else None
    return None if v is None else int(v)


def _tag_list(tags, key, kind=int):
    v = tags.get(key, ())
    return [kind(x) for x in (v if isinstance(v, tuple) else (v,))]


# --------------------------------------------------------------------------- npy


def _npy(path, what: str, shape: str, ok) -> tuple[np.ndarray, int]:
    a, start = load_npy(read_bytes(path))
    if not ok(a.shape):
        raise fail(f"a {what} .npy must hold {shape} array, got shape {a.shape}", offset=8)
    if a.dtype == np.bool_ or not (np.issubdtype(a.dtype, np.floating) or np.issubdtype(a.dtype, np.integer)):
        raise fail(f"a {what} .npy must hold real numbers, got dtype {a.dtype}", offset=8)
    return a, start


def _npy_grid(path):
    a, start = _npy(path, "height-field", "a 2D", lambda s: len(s) == 2)
    inf = np.flatnonzero(np.isinf(np.ravel(a, order="K"))) if a.dtype.kind == "f" else ()
    if len(inf):
        raise fail(f"heights has an infinite value ({np.ravel(a, order='K')[inf[0]]}; NaN marks NODATA)",
                   offset=start + int(inf[0]) * a.dtype.itemsize)
    return a, None


def _npy_points(path):
    return _npy(path, "point-cloud", "an (n, 3)", lambda s: len(s) == 2 and s[1] == 3)[0]


# --------------------------------------------------------------------------- xyz


def _xyz(path):
    lines = read_bytes(path).decode("latin-1").splitlines()
    rows, where = [], []
    for lineno, raw in enumerate(lines, 1):
        tok = raw.split("#", 1)[0].replace(",", " ").split()
        if not tok:
            continue
        if len(tok) < 3:
            raise fail(f"expected 'x y z ...', got {raw.strip()!r}", lineno)
        rows.append(tok[:3])
        where.append(lineno)
    if not rows:
        raise fail("no points in the file (no 'x y z' line)", max(len(lines), 1))
    return _floats(rows, zip(where, rows))


# --------------------------------------------------------------------------- PLY (vertices only)


def _ply_points(path):
    # the vertices only, without building a TriMesh (a scan has no faces and may hold NaN)
    elements, values = read_ply_elements(path)
    vertex = next((el for el in elements if el.name == "vertex"), None)
    if vertex is None:
        raise fail("PLY header has no 'vertex' element", 1)
    v = values["vertex"]
    missing = [a for a in "xyz" if not isinstance(v.get(a), np.ndarray)]
    if missing:
        raise fail(f"the 'vertex' element has no scalar {', '.join(missing)} propert{'y' if len(missing) == 1 else 'ies'}", vertex.line)
    return np.column_stack([v[a].astype(np.float64) for a in "xyz"])


# --------------------------------------------------------------------------- PCD

_PCD_KINDS = {("I", 1): "i1", ("I", 2): "i2", ("I", 4): "i4", ("I", 8): "i8",
              ("U", 1): "u1", ("U", 2): "u2", ("U", 4): "u4", ("U", 8): "u8",
              ("F", 4): "f4", ("F", 8): "f8"}  # fmt: skip


_EOL = re.compile(rb"\r\n|\n|\r")
_LZF_MAX_RATIO = 132  # an LZF chunk of 2 or 3 bytes expands to at most 264: no block decompresses beyond this


class _Pcd(NamedTuple):
    fields: list[str]
    dtypes: list[np.dtype]
    counts: list[int]
    width: int
    height: int
    points: int
    data: str
    body: int  # byte offset of the data
    body_line: int  # line number of the first data line
    fields_line: int


def _pcd_header(raw: bytes) -> _Pcd:
    entries: dict[str, tuple[list[str], int]] = {}
    pos, lineno = 0, 0
    while True:
        if pos >= len(raw):
            raise fail("PCD header has no DATA line", lineno or 1)
        m = _EOL.search(raw, pos)  # \n, \r\n or \r
        eol, after = (m.start(), m.end()) if m else (len(raw), len(raw))
        line = raw[pos:eol].decode("latin-1")
        pos, lineno = after, lineno + 1
        tok = line.split()
        if not tok or tok[0].startswith("#"):
            continue
        key = tok[0].upper()
        if key not in ("VERSION", "FIELDS", "SIZE", "TYPE", "COUNT", "WIDTH", "HEIGHT", "VIEWPOINT", "POINTS", "DATA"):
            raise fail(f"unknown PCD header keyword {tok[0]!r}", lineno)
        entries[key] = (tok[1:], lineno)
        if key == "DATA":
            break
    for key in ("FIELDS", "SIZE", "TYPE", "WIDTH"):
        if key not in entries:
            raise fail(f"PCD header has no {key} line", entries["DATA"][1])
    fields, fl = entries["FIELDS"]
    n = len(fields)

    def ints(key, default=None):
        if key not in entries:
            return default
        vals, ln = entries[key]
        try:
            out = [int(v) for v in vals]
        except ValueError:
            raise fail(f"{key} must be integers, got {' '.join(vals)!r}", ln) from None
        if any(v < 0 for v in out):
            raise fail(f"{key} must be non-negative, got {' '.join(vals)!r}", ln)
        return out

    sizes, counts = ints("SIZE"), ints("COUNT", [1] * n)
    types, tl = entries["TYPE"]
    for key, vals in (("SIZE", sizes), ("TYPE", types), ("COUNT", counts)):
        if len(vals) != n:
            raise fail(f"{key} has {len(vals)} entries, FIELDS names {n}", entries[key][1] if key in entries else fl)
    dtypes = []
    for name, t, s in zip(fields, types, sizes):
        kind = _PCD_KINDS.get((t.upper(), s))
        if kind is None:
            raise fail(f"field {name!r} has TYPE {t} SIZE {s}, which PCD does not define", tl)
        dtypes.append(np.dtype("<" + kind))
    width = (ints("WIDTH") or [0])[0]
    height = (ints("HEIGHT") or [1])[0]
    points = ints("POINTS", [width * height])[0]
    if points != width * height:
        raise fail(f"POINTS {points} is not WIDTH * HEIGHT = {width} * {height}", entries.get("POINTS", ([], fl))[1])
    data_tok, dl = entries["DATA"]
    kind = data_tok[0].lower() if data_tok else ""
    if kind not in ("ascii", "binary", "binary_compressed"):
        raise fail(f"unknown PCD DATA kind {' '.join(data_tok)!r} (expected ascii, binary or binary_compressed)", dl)
    return _Pcd(fields, dtypes, counts, width, height, points, kind, pos, lineno + 1, fl)


def _pcd_xyz(path) -> tuple[np.ndarray, _Pcd]:
    """``(POINTS, 3) float64`` x, y, z of a PCD file in record order (NaN kept) and its header."""
    raw = read_bytes(path)
    h = _pcd_header(raw)
    missing = [a for a in "xyz" if a not in h.fields]
    if missing:
        raise fail(f"PCD FIELDS has no {', '.join(missing)} (fields: {' '.join(h.fields)})", h.fields_line)
    idx = [h.fields.index(a) for a in "xyz"]
    n = h.points
    if h.data == "ascii":
        col = np.concatenate([[0], np.cumsum(h.counts)])
        width = int(col[-1])
        lines = raw[h.body :].decode("latin-1").splitlines()
        rows = [(ln, t) for ln, t in ((ln, line.split()) for ln, line in enumerate(lines, h.body_line)) if t]
        if len(rows) < n:
            raise fail(f"PCD announces {n} points, the data has {len(rows)} lines", rows[-1][0] if rows else h.body_line)
        for ln, t in rows[:n]:
            if len(t) != width:
                raise fail(f"expected {width} values (the FIELDS' COUNTs), got {len(t)}", ln)
        cols = [int(col[i]) for i in idx]
        picked = [(ln, [t[c] for c in cols]) for ln, t in rows[:n]]
        return _floats([t for _, t in picked], picked).reshape(n, 3), h
    itemsizes = [d.itemsize * c for d, c in zip(h.dtypes, h.counts)]
    record = sum(itemsizes)
    if h.data == "binary":
        need = n * record
        if len(raw) - h.body < need:
            k = (len(raw) - h.body) // max(record, 1)
            raise fail(f"binary PCD is truncated: {n} points of {record} bytes need {need} bytes after the header, "
                       f"the file has {len(raw) - h.body}; point {k}, which starts here, is cut off or missing",
                       offset=h.body + k * record)
        dtype = np.dtype({"names": [f"f{i}" for i in range(len(h.fields))],
                          "formats": [(d, (c,)) if c != 1 else d for d, c in zip(h.dtypes, h.counts)]})  # fmt: skip
        rec = np.frombuffer(raw, dtype, n, h.body)
        return np.column_stack([rec[f"f{i}"].reshape(n, -1)[:, 0].astype(np.float64) for i in idx]), h
    if len(raw) - h.body < 8:
        raise fail("binary_compressed PCD is truncated: no compressed/uncompressed size words after the header",
                   offset=h.body)
    csize, usize = (int(v) for v in np.frombuffer(raw, "<u4", 2, h.body))
    if usize != n * record:
        raise fail(f"binary_compressed PCD says {usize} uncompressed bytes, {n} points of {record} bytes are {n * record}",
                   offset=h.body + 4)
    start = h.body + 8
    if len(raw) - start < csize:
        raise fail(f"binary_compressed PCD is truncated: {csize} compressed bytes announced, the file has {len(raw) - start}",
                   offset=h.body)
    if usize > _LZF_MAX_RATIO * csize + 64:
        raise fail(f"{csize} LZF bytes cannot decompress to the {usize} announced", offset=h.body)
    status, at, plain = _lzf(raw[start : start + csize], usize)
    if status:
        raise fail(f"bad LZF data: {_LZF_ERRORS[status]} ({usize} bytes announced)", offset=start + at)
    offsets = np.concatenate([[0], np.cumsum(np.array(itemsizes, np.int64) * n)])
    cols = []
    for i in idx:
        a = np.frombuffer(plain, h.dtypes[i], n * h.counts[i], int(offsets[i]))
        cols.append(a.reshape(n, h.counts[i])[:, 0].astype(np.float64))
    return np.column_stack(cols), h


def _pcd_points(path):
    return _pcd_xyz(path)[0]


def _pcd_grid(path):
    xyz, h = _pcd_xyz(path)
    if h.height <= 1:
        raise fail(f"PCD is not organised (HEIGHT {h.height}): read it with read_points")
    z = np.where(np.isfinite(xyz).all(axis=1), xyz[:, 2], np.nan)
    return z.reshape(h.height, h.width), 1.0


# --------------------------------------------------------------------------- LZF

_LZF_ERRORS = {
    1: "a literal run goes past the end of the compressed data",
    2: "the data decompresses to more bytes than announced",
    3: "a back-reference points before the start of the output",
    4: "a back-reference is cut off by the end of the compressed data",
    5: "the data decompresses to fewer bytes than announced",
}


def lzf_decompress(data: bytes, size: int) -> bytes:
    """Decompress an LZF block (liblzf's format, as PCD ``binary_compressed`` uses) to exactly ``size`` bytes.

    The stream is a sequence of chunks, each starting with a control byte
    ``c``: ``c < 32`` is a literal run of the next ``c + 1`` bytes; otherwise it
    is a back-reference of length ``(c >> 5) + 2`` (when ``c >> 5`` is 7, the
    next byte is added to it) to the bytes starting ``((c & 31) << 8 | next
    byte) + 1`` before the current output position (the source may overlap the
    output, which repeats a pattern). Raises ``MeshError`` naming the byte
    offset in ``data`` of a malformed chunk, or when the output size differs.
    """
    if size < 0:
        raise MeshError(f"LZF output size must be >= 0, got {size}")
    status, at, out = _lzf(data, size)
    if status:
        raise MeshError(f"bad LZF data at compressed byte {at}: {_LZF_ERRORS[status]} ({size} bytes announced)")
    return out


def _lzf(data: bytes, size: int) -> tuple[int, int, bytes]:
    """``(status, byte offset in data of a bad chunk, output)``; status 0 is success (see _LZF_ERRORS)."""
    src = np.frombuffer(bytes(data), np.uint8)
    out = np.empty(int(size), np.uint8)
    from .._kernels.lzf import lzf_decode  # numba: loaded only when a compressed PCD is read

    status, at = lzf_decode(src, out)
    return int(status), int(at), out.tobytes()
