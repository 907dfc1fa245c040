"""Height-field and point-cloud readers, LZF, and Deb's phase-1 scan preparation.

Each reader is checked on a small file written here from a known array (by
Pillow for PNG/TIFF, by hand for the rest, LZF by a tiny compressor written
below), then on the real files in shared/data/terrain (fuji against pydelatin's
decoder, office1 against the pinhole-camera structure of an organised cloud).
The preparation functions are checked against brute force.
"""

from __future__ import annotations

import struct

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from jaxmesh import MeshError
from jaxmesh.ga.prepare import crop, merge_scans, remove_duplicates, remove_outliers, transform_points
from jaxmesh.io.terrain import HeightField, _pcd_xyz, as_heightfield, lzf_decompress, read_heightfield, read_points

RNG = np.random.default_rng(8)


# --------------------------------------------------------------------------- HeightField


def test_heightfield_points_and_indices_follow_the_convention():
    h = np.array([[1.0, np.nan, 3.0], [4.0, 5.0, np.nan]])
    hf = as_heightfield(h, spacing=2.0)
    want = [(c * 2.0, r * 2.0, h[r, c]) for r in range(2) for c in range(3) if not np.isnan(h[r, c])]
    assert hf.shape == (2, 3) and hf.spacing == 2.0 and hf.source is None
    assert hf.points().dtype == np.float64 and np.array_equal(hf.points(), np.array(want))
    assert np.array_equal(hf.indices(), [0, 2, 3, 4]) and hf.indices().dtype == np.int64
    assert np.array_equal(hf.valid, ~np.isnan(h))
    # a copy, not a view; the input is untouched; a HeightField passes through with its spacing unless overridden
    assert not np.shares_memory(hf.heights, h) and np.isnan(h[0, 1]) and h[0, 0] == 1.0
    assert as_heightfield(hf).spacing == 2.0 and as_heightfield(hf, spacing=3).spacing == 3.0
    assert as_heightfield(np.arange(4).reshape(2, 2)).heights.dtype == np.float64


@pytest.mark.parametrize(
    "data, spacing, match",
    [
        (np.zeros(5), None, r"2D"),
        (np.zeros((1, 5)), None, r"at least 2 x 2"),
        (np.array([[0.0, 1.0], [np.inf, 2.0]]), None, r"heights\[1, 0\] is inf"),
        (np.zeros((2, 2)) + 0j, None, r"real"),
        (np.zeros((2, 2), bool), None, r"real"),
        (np.zeros((2, 2)), 0.0, r"spacing .* got 0.0"),
        (np.zeros((2, 2)), np.nan, r"spacing"),
        (np.array([[0.0, np.nan], [np.nan, 1.0]]), None, r"at least 3 valid samples, got 2"),
    ],
)
def test_as_heightfield_rejects(data, spacing, match):
    with pytest.raises(MeshError, match=match):
        as_heightfield(data, spacing=spacing)


# --------------------------------------------------------------------------- ESRI ASCII grid

GRID = np.array([[10.0, 11.5, -9999.0, 13.0], [14.0, 15.0, 16.25, -9999.0], [-1.0, 0.0, 2.0, 3.0]])


def _asc_text(header: list[str], values: np.ndarray, per_line=None) -> str:
    flat = [repr(float(v)) if not float(v).is_integer() else str(int(v)) for v in values.ravel()]
    per_line = per_line or values.shape[1]
    rows = [" ".join(flat[i : i + per_line]) for i in range(0, len(flat), per_line)]
    return "\n".join(header + rows) + "\n"


@pytest.mark.parametrize(
    "header, per_line, nodata",
    [
        (["ncols 4", "nrows 3", "xllcorner 0.5", "yllcorner -2", "cellsize 2.5", "NODATA_value -9999"], None, True),
        (["NODATA_VALUE  -9999.0", "CELLSIZE 2.5", "YLLCENTER 3", "XLLCENTER 1", "NROWS 3", "NCOLS 4"], None, True),
        (["nCols\t4", "nRows\t3", "xllcorner 0", "yllcenter 0", "cellsize 2.5"], None, False),  # no NODATA
        (["ncols 4", "nrows 3", "xllcorner 0", "yllcorner 0", "cellsize 2.5", "nodata_value -9999"], 5, True),  # wrapped
    ],
)
def test_asc_matches_the_array_written(tmp_path, header, per_line, nodata):
    path = tmp_path / "g.ASC"
    path.write_text(_asc_text(header, GRID, per_line))
    hf = read_heightfield(path)
    want = np.where(GRID == -9999, np.nan, GRID) if nodata else GRID
    assert hf.shape == (3, 4) and hf.spacing == 2.5 and hf.source == str(path)
    assert np.array_equal(hf.heights, want, equal_nan=True)
    assert read_heightfield(path, spacing=1.0).spacing == 1.0
    assert not hf.heights.flags.writeable


@pytest.mark.parametrize(
    "header, body_edit, line, match",
    [
        (["ncols 4", "nrows 3", "xllcorner 0", "yllcorner 0", "cellsize 1"], ("16.25", "1O.5"), 7, r"'1O.5' is not a number"),
        (["ncols 4", "nrows 3", "xllcorner 0", "yllcorner 0"], None, 4, r"no cellsize"),
        (["ncols 4", "nrows 3", "xllcorner 0", "xllcenter 0", "yllcorner 0", "cellsize 1"], None, 4, r"both xllcorner and xllcenter"),
        (["ncols 4", "nrows 3", "xllcorner 0", "yllcorner 0", "cellsize 1", "zunits m"], None, 6, r"unknown .* 'zunits'"),
        (["ncols 4.5", "nrows 3", "xllcorner 0", "yllcorner 0", "cellsize 1"], None, 1, r"ncols must be a positive integer"),
        (["ncols 4", "nrows 3", "xllcorner 0", "yllcorner 0", "cellsize -1"], None, 5, r"cellsize must be"),
        (["ncols 4", "nrows 4", "xllcorner 0", "yllcorner 0", "cellsize 1"], None, 8, r"12 values, the header announces .* 16"),
        (["ncols 4", "nrows 2", "xllcorner 0", "yllcorner 0", "cellsize 1"], None, 8, r"more than nrows \* ncols"),
    ],
)
def test_asc_errors_name_the_line(tmp_path, header, body_edit, line, match):
    text = _asc_text(header, GRID)
    if body_edit:
        text = text.replace(*body_edit)
    path = tmp_path / "bad.asc"
    path.write_text(text)
    with pytest.raises(MeshError, match=match) as e:
        read_heightfield(path)
    assert e.value.line == line and str(path) in str(e.value)


def test_unknown_extension(tmp_path):
    with pytest.raises(MeshError, match=r"unknown height-field extension '.dem'"):
        read_heightfield(tmp_path / "x.dem")
    with pytest.raises(MeshError, match=r"unknown point-cloud extension '.las'"):
        read_points(tmp_path / "x.las")


# --------------------------------------------------------------------------- Terrain-RGB PNG


@pytest.mark.parametrize("alpha", [False, True])
def test_terrain_rgb_png_matches_the_codes_written(tmp_path, alpha):
    from PIL import Image

    code = RNG.integers(0, 2**24, size=(5, 7))
    code[0, :3] = [0, 100000, 2**24 - 1]  # -10000 m, 0 m, the top of the range
    rgb = np.stack([code >> 16, (code >> 8) & 255, code & 255], axis=-1).astype(np.uint8)
    want = code / 10.0 - 10000.0
    if alpha:
        a = np.full(code.shape + (1,), 255, np.uint8)
        a[2, 3] = a[4, 0] = 0
        rgb = np.concatenate([rgb, a], axis=-1)
        want[2, 3] = want[4, 0] = np.nan
    path = tmp_path / "t.png"
    Image.fromarray(rgb).save(path)
    hf = read_heightfield(path)
    assert hf.spacing == 1.0 and np.array_equal(hf.heights, want, equal_nan=True)
    assert abs(hf.heights[0, 1]) == 0.0 and hf.heights[0, 0] == -10000.0


def test_terrain_rgb_rejects_grey_png(tmp_path):
    from PIL import Image

    path = tmp_path / "g.png"
    Image.fromarray(np.zeros((4, 4), np.uint8)).save(path)
    with pytest.raises(MeshError, match=r"RGB or RGBA, got Pillow mode 'L'"):
        read_heightfield(path)


# --------------------------------------------------------------------------- GeoTIFF


@pytest.mark.parametrize("compression", [None, "tiff_deflate"])
def test_float32_geotiff_with_nodata_tag(tmp_path, compression):
    from PIL import Image, TiffImagePlugin

    h = RNG.normal(size=(6, 9)).astype(np.float32) * 100
    h[1, 2] = h[5, 8] = -3.4028234663852886e38  # GDAL's usual float32 NODATA, given in float64 text
    info = TiffImagePlugin.ImageFileDirectory_v2()
    info[42113], info.tagtype[42113] = "-3.4028234663852886e+38", 2
    info[33550], info.tagtype[33550] = (30.5, 30.5, 0.0), 12
    path = tmp_path / "h.TIF"
    Image.fromarray(h).save(path, tiffinfo=info, **({"compression": compression} if compression else {}))
    hf = read_heightfield(path)
    want = h.astype(np.float64)
    want[1, 2] = want[5, 8] = np.nan
    assert hf.spacing == 30.5 and np.array_equal(hf.heights, want, equal_nan=True)


def _tiff_float64(path, h: np.ndarray, nodata: str, endian: str, rows_per_strip: int):
    """A minimal uncompressed float64 TIFF (Pillow cannot write one), several strips, GDAL_NODATA and a pixel scale."""
    e = "<" if endian == "II" else ">"
    rows, cols = h.shape
    strips = [h[r : r + rows_per_strip].astype(e + "f8").tobytes() for r in range(0, rows, rows_per_strip)]
    k = len(strips)
    scale, text = struct.pack(e + "3d", 7.0, 7.0, 0.0), nodata.encode() + b"\0"
    assert k > 1 and len(text) > 4  # so that every list below is stored after the IFD
    scale_at = 8 + 2 + 12 * 12 + 4  # 12 tags, then the next-IFD word
    text_at = scale_at + len(scale)
    offsets_at = text_at + len(text)
    counts_at = offsets_at + 4 * k
    data_at = counts_at + 4 * k
    offsets = (data_at + np.cumsum([0] + [len(s) for s in strips[:-1]])).tolist()

    def long(v):
        return struct.pack(e + "I", v)

    entries = [(256, 4, 1, long(cols)), (257, 4, 1, long(rows)), (258, 4, 1, long(64)), (259, 4, 1, long(1)),
               (262, 4, 1, long(1)), (273, 4, k, long(offsets_at)), (277, 4, 1, long(1)), (278, 4, 1, long(rows_per_strip)),
               (279, 4, k, long(counts_at)), (339, 4, 1, long(3)), (33550, 12, 3, long(scale_at)),
               (42113, 2, len(text), long(text_at))]  # fmt: skip
    ifd = struct.pack(e + "H", len(entries)) + b"".join(struct.pack(e + "HHI", *t[:3]) + t[3] for t in entries) + long(0)
    lists = struct.pack(e + f"{k}I", *offsets) + struct.pack(e + f"{k}I", *[len(s) for s in strips])
    head = (b"II*\0" if endian == "II" else b"MM\0*") + long(8)
    path.write_bytes(head + ifd + scale + text + lists + b"".join(strips))


@pytest.mark.parametrize("endian", ["II", "MM"])
def test_float64_geotiff_by_hand(tmp_path, endian):
    h = RNG.normal(size=(5, 3)) * 1e3
    h[0, 0] = h[4, 1] = -9999.0
    path = tmp_path / "h.tiff"
    _tiff_float64(path, h, "-9999", endian, rows_per_strip=2)
    hf = read_heightfield(path)
    want = h.copy()
    want[0, 0] = want[4, 1] = np.nan
    assert hf.spacing == 7.0 and np.array_equal(hf.heights, want, equal_nan=True)


# --------------------------------------------------------------------------- LZF


def lzf_compress(data: bytes) -> bytes:
    """Greedy LZF compressor (liblzf's format; matches of 3..264 bytes, up to 8192 back)."""
    out, lit, i, last = bytearray(), bytearray(), 0, {}

    def flush():
        for k in range(0, len(lit), 32):
            chunk = lit[k : k + 32]
            out.append(len(chunk) - 1)
            out.extend(chunk)
        lit.clear()

    while i < len(data):
        j = last.get(data[i : i + 3])
        last[data[i : i + 3]] = i
        length = 0
        if j is not None and i - j - 1 < 8192:
            while length < 264 and i + length < len(data) and data[j + length] == data[i + length]:
                length += 1
        if length >= 3:
            flush()
            off, n = i - j - 1, length - 2
            if n < 7:
                out += bytes([(n << 5) | (off >> 8), off & 255])
            else:
                out += bytes([(7 << 5) | (off >> 8), n - 7, off & 255])
            i += length
        else:
            lit.append(data[i])
            i += 1
    flush()
    return bytes(out)


@pytest.mark.parametrize(
    "data",
    [b"", b"x", b"abcabcabcabcabcabcabcabc" * 20, bytes(1000), RNG.integers(0, 256, 5000, dtype=np.uint8).tobytes(),
     np.repeat(RNG.integers(0, 4, 3000, dtype=np.uint8), 3).tobytes()],  # fmt: skip
)
def test_lzf_round_trip(data):
    packed = lzf_compress(data)
    assert lzf_decompress(packed, len(data)) == data


def test_lzf_hand_built_streams():
    # literal "ab", then a 5-byte reference 2 back (overlapping), then a 7+1+2 = 10-byte reference 1 back
    stream = bytes([1]) + b"ab" + bytes([(3 << 5) | 0, 1]) + bytes([(7 << 5) | 0, 1, 0])
    assert lzf_decompress(stream, 17) == b"ab" + b"ababa" + b"a" * 10
    # a reference 288 bytes back (offset bits in the control byte): literals 0..255, 0..31, then bytes 0..2 again
    lit = bytes(range(256)) + bytes(range(32))
    stream2 = b"".join(bytes([31]) + lit[k : k + 32] for k in range(0, 288, 32)) + bytes([(1 << 5) | 1, 31])
    assert lzf_decompress(stream2, 291) == lit + bytes([0, 1, 2])
    with pytest.raises(MeshError, match=r"byte 0: a back-reference points before the start"):
        lzf_decompress(bytes([(1 << 5), 0]), 3)
    with pytest.raises(MeshError, match=r"byte 0: a literal run goes past the end"):
        lzf_decompress(bytes([4]) + b"ab", 5)
    with pytest.raises(MeshError, match=r"fewer bytes than announced"):
        lzf_decompress(bytes([1]) + b"ab", 3)
    with pytest.raises(MeshError, match=r"byte 3: the data decompresses to more bytes"):
        lzf_decompress(stream, 6)
    with pytest.raises(MeshError, match=r"byte 3: a back-reference is cut off"):
        lzf_decompress(bytes([1]) + b"ab" + bytes([(3 << 5)]), 7)


# --------------------------------------------------------------------------- PCD


def _cloud(n: int):
    xyz = RNG.normal(size=(n, 3)) * [1.0, 2.0, 0.5] + [0, 0, 3]
    xyz[3] = [np.nan, np.nan, np.nan]
    xyz[7, 2] = np.inf
    return xyz.astype(np.float32)


def _write_pcd(path, xyz32: np.ndarray, data: str, width: int, height: int):
    """x y z float32, an rgb uint32 and a 2-count int16 field, as PCL writes them."""
    n = len(xyz32)
    rgb = RNG.integers(0, 2**24, n).astype("<u4")
    extra = RNG.integers(-500, 500, (n, 2)).astype("<i2")
    header = (
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x rgb y z normal\nSIZE 4 4 4 4 2\n"
        f"TYPE F U F F I\nCOUNT 1 1 1 1 2\nWIDTH {width}\nHEIGHT {height}\nVIEWPOINT 0 0 0 1 0 0 0\n"
        f"POINTS {n}\nDATA {data}\n"
    )
    cols = [xyz32[:, :1].astype("<f4"), rgb[:, None], xyz32[:, 1:2].astype("<f4"), xyz32[:, 2:].astype("<f4"), extra]
    if data == "ascii":
        body = "".join(
            f"{repr(float(cols[0][i, 0]))} {rgb[i]} {repr(float(cols[2][i, 0]))} {repr(float(cols[3][i, 0]))} {extra[i, 0]} {extra[i, 1]}\n"
            for i in range(n)
        ).encode()
    elif data == "binary":
        rec = np.zeros(n, [("x", "<f4"), ("rgb", "<u4"), ("y", "<f4"), ("z", "<f4"), ("normal", "<i2", (2,))])
        rec["x"], rec["rgb"], rec["y"], rec["z"], rec["normal"] = cols[0][:, 0], rgb, cols[2][:, 0], cols[3][:, 0], extra
        body = rec.tobytes()
    else:
        plain = b"".join(np.ascontiguousarray(c).tobytes() for c in cols)
        packed = lzf_compress(plain)
        body = struct.pack("<II", len(packed), len(plain)) + packed
    path.write_bytes(header.encode() + body)


@pytest.mark.parametrize("data", ["ascii", "binary", "binary_compressed"])
def test_pcd_points_and_organised_grid(tmp_path, data):
    xyz = _cloud(60)
    path = tmp_path / f"c_{data}.pcd"
    _write_pcd(path, xyz, data, 10, 6)
    p = read_points(path)
    finite = np.isfinite(xyz).all(axis=1)
    assert p.dtype == np.float64 and np.array_equal(p, xyz[finite].astype(np.float64))
    hf = read_heightfield(path)
    want = np.where(finite, xyz[:, 2], np.nan).reshape(6, 10)
    assert hf.spacing == 1.0 and np.array_equal(hf.heights, want, equal_nan=True)


def test_pcd_errors(tmp_path):
    path = tmp_path / "u.pcd"
    _write_pcd(path, _cloud(12), "ascii", 12, 1)
    with pytest.raises(MeshError, match=r"not organised"):
        read_heightfield(path)
    lines = path.read_text().splitlines()
    lines[14] = lines[14].replace(" ", " oops ", 1)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(MeshError, match=r"expected 6 values") as e:
        read_points(path)
    assert e.value.line == 15
    _write_pcd(path, _cloud(12), "binary", 12, 1)
    raw = path.read_bytes()
    path.write_bytes(raw[:-5])
    with pytest.raises(MeshError, match=r"truncated"):
        read_points(path)
    path.write_bytes(raw.replace(b"FIELDS x rgb y z", b"FIELDS a rgb y z"))
    with pytest.raises(MeshError, match=r"FIELDS has no x") as e:
        read_points(path)
    assert e.value.line == 3
    path.write_bytes(raw.replace(b"DATA binary", b"DATA zip"))
    with pytest.raises(MeshError, match=r"unknown PCD DATA kind 'zip'") as e:
        read_points(path)
    assert e.value.line == 11


# --------------------------------------------------------------------------- xyz, ply, npy


def test_xyz(tmp_path):
    xyz = RNG.normal(size=(6, 3))
    lines = ["# x y z r g b", ""] + [" ".join(repr(float(v)) for v in row) + " 12 34 56  # note" for row in xyz]
    lines[4] = "nan 1 2"
    path = tmp_path / "s.xyz"
    path.write_text("\n".join(lines) + "\n")
    want = np.delete(xyz, 2, axis=0)
    assert np.array_equal(read_points(path), want)
    lines[6] = "1.0 2.0"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(MeshError, match=r"expected 'x y z") as e:
        read_points(path)
    assert e.value.line == 7
    lines[6] = "1.0 2.0 three"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(MeshError, match=r"'three' is not a number") as e:
        read_points(path)
    assert e.value.line == 7


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian", "binary_big_endian"])
def test_ply_vertex_only(tmp_path, fmt):
    xyz = RNG.normal(size=(9, 3))
    xyz[4, 1] = np.nan
    head = f"ply\nformat {fmt} 1.0\nelement vertex 9\nproperty double x\nproperty double y\nproperty double z\nproperty uchar red\nend_header\n"
    if fmt == "ascii":
        body = "".join(f"{a!r} {b!r} {c!r} 7\n" for a, b, c in xyz.tolist()).encode()
    else:
        e = "<" if fmt == "binary_little_endian" else ">"
        rec = np.zeros(9, [("p", e + "f8", (3,)), ("r", "u1")])
        rec["p"], rec["r"] = xyz, 7
        body = rec.tobytes()
    path = tmp_path / "v.ply"
    path.write_bytes(head.encode() + body)
    assert np.array_equal(read_points(path), np.delete(xyz, 4, axis=0))


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian"])
def test_ply_points_and_read_ply_share_one_parser(tmp_path, monkeypatch, fmt):
    import inspect

    from jaxmesh.io import ply, read_ply, terrain

    xyz = RNG.normal(size=(4, 3))
    head = (f"ply\nformat {fmt} 1.0\nelement vertex 4\nproperty double x\nproperty double y\nproperty double z\n"
            "element face 2\nproperty list uchar int vertex_indices\nend_header\n")
    faces = [[0, 1, 2], [0, 2, 3]]
    if fmt == "ascii":
        body = ("".join(f"{a!r} {b!r} {c!r}\n" for a, b, c in xyz.tolist()) + "3 0 1 2\n3 0 2 3\n").encode()
    else:
        body = xyz.astype("<f8").tobytes() + b"".join(struct.pack("<B3i", 3, *f) for f in faces)
    path = tmp_path / "s.ply"
    path.write_bytes(head.encode() + body)
    elements, values = ply.read_ply_elements(path)
    assert [(el.name, el.count, el.line) for el in elements] == [("vertex", 4, 3), ("face", 2, 7)]
    counts, flat = values["face"]["vertex_indices"]
    assert np.array_equal(counts, [3, 3]) and np.array_equal(flat, np.ravel(faces))
    # both readers go through it, and terrain no longer reaches into ply's private helpers
    seen = []
    monkeypatch.setattr(terrain, "read_ply_elements", lambda p: seen.append("points") or ply.read_ply_elements(p))
    assert np.array_equal(read_points(path), xyz) and seen == ["points"]
    assert np.array_equal(read_ply(path).points, xyz)
    assert "from .ply import _" not in inspect.getsource(terrain)


def test_npy(tmp_path):
    grid, pts = RNG.normal(size=(3, 4)), RNG.normal(size=(5, 3))
    grid[1, 1] = np.nan
    np.save(tmp_path / "g.npy", grid)
    np.save(tmp_path / "p.npy", pts)
    assert np.array_equal(read_heightfield(tmp_path / "g.npy", spacing=0.5).heights, grid, equal_nan=True)
    assert np.array_equal(read_points(tmp_path / "p.npy"), pts)
    with pytest.raises(MeshError, match=r"\(n, 3\) array, got shape \(3, 4\)"):
        read_points(tmp_path / "g.npy")
    np.save(tmp_path / "v.npy", np.zeros(5))
    with pytest.raises(MeshError, match=r"2D array, got shape \(5,\)"):
        read_heightfield(tmp_path / "v.npy")


# --------------------------------------------------------------------------- real files


def _asc_tokens(path):
    lines = path.read_text().split("\n")
    return " ".join(lines[6:]).split()


@pytest.mark.parametrize(
    "name, shape, spacing, nodata",
    [
        ("SRTMGL3_40.09_-105.55_40.21_-105.35.asc", (144, 240), 0.000833333333, "0"),
        ("hugo_site.asc", (55, 76), 10.0, "-9999"),
        ("west_bijou_escarpment_snippet.asc", (67, 129), 0.000277777778, "-32768"),
    ],
)
def test_real_asc(data, name, shape, spacing, nodata):
    path = data("terrain/" + name)
    hf = read_heightfield(path)
    tokens = _asc_tokens(path)
    values = np.array([float(t) for t in tokens if t != nodata])
    assert hf.shape == shape and hf.spacing == spacing
    assert np.count_nonzero(~hf.valid) == tokens.count(nodata)
    assert np.nanmin(hf.heights) == values.min() and np.nanmax(hf.heights) == values.max()
    if name.startswith("hugo"):
        assert tokens.count(nodata) > 1000  # the basin is masked


def test_real_fuji_png(data):
    path = data("terrain/fuji.png")
    hf = read_heightfield(path)
    assert hf.shape == (512, 512) and hf.valid.all()
    assert round(float(hf.heights.min()), 1) == 13.7 and round(float(hf.heights.max()), 1) == 3751.0
    util = pytest.importorskip("pydelatin.util")
    from PIL import Image

    with Image.open(path) as im:
        assert np.allclose(hf.heights, util.decode_ele(np.asarray(im), "mapbox"), rtol=0, atol=1e-9)


def test_real_geotiff(data):
    hf = read_heightfield(data("terrain/tin-terrain_egm84-epsg3857.tif"))
    assert hf.shape == (510, 624) and hf.valid.all() and hf.spacing == pytest.approx(64187.51096011377)
    assert -108 < hf.heights.min() < -107 and 81 < hf.heights.max() < 82
    assert hf.heights.dtype == np.float64


def test_real_point_clouds(data):
    xyz_path = data("terrain/trimesh_points_agisoft.xyz")
    assert np.array_equal(read_points(xyz_path), np.loadtxt(xyz_path)[:, :3])
    bunny = read_points(data("terrain/pcl_bunny.pcd"))
    lamp = read_points(data("terrain/pcl_lamppost.pcd"))
    assert bunny.shape == (397, 3) and lamp.shape == (1771, 3)
    assert np.array_equal(bunny[0], [0.0054216, 0.11349, 0.040749])  # ASCII values as written, not rounded to float32
    assert np.ptp(bunny, axis=0).max() < 0.2  # a bunny ~15 cm tall


def test_real_office1_binary_compressed(data):
    path = data("terrain/pcl_office1.pcd")
    xyz, header = _pcd_xyz(path)
    assert (header.width, header.height, header.data) == (640, 480, "binary_compressed")
    finite = np.isfinite(xyz).all(axis=1)
    assert 0.5 * 307200 < finite.sum() < 307200  # a real depth image: most pixels, not all
    assert np.array_equal(np.isnan(xyz).any(axis=1), ~finite)  # invalid pixels are NaN in all of x, y, z
    p = read_points(path)
    hf = read_heightfield(path)
    assert len(p) == finite.sum() == hf.valid.sum() == 254456 and hf.shape == (480, 640)  # count pinned from this decoder
    assert np.array_equal(p[:, 2], hf.heights.ravel()[hf.indices()])  # both in row-major pixel order
    assert 0.3 < np.nanmin(hf.heights) and np.nanmax(hf.heights) < 10  # depths of an office, in metres
    # a pinhole camera: column = f * x / z + cx and row = f * y / z + cy, so the decode put
    # every value in its pixel iff these linear fits are near exact
    rows, cols = np.divmod(np.flatnonzero(finite), 640)
    for coord, pixel in ((0, cols), (1, rows)):
        ratio = xyz[finite, coord] / xyz[finite, 2]
        fit = np.polyfit(ratio, pixel, 1)
        assert 400 < fit[0] < 700 and np.abs(np.polyval(fit, ratio) - pixel).max() < 0.01  # measured 2e-4 px


# --------------------------------------------------------------------------- prepare.py


def _rigid(angles_deg, shift):
    t = np.eye(4)
    t[:3, :3] = Rotation.from_euler("xyz", angles_deg, degrees=True).as_matrix()
    t[:3, 3] = shift
    return t


def test_transform_points_and_validation():
    p = RNG.normal(size=(7, 3))
    t = _rigid([10, 20, 30], [1, 2, 3])
    want = np.array([t[:3, :3] @ q + t[:3, 3] for q in p])
    assert np.allclose(transform_points(p, t), want, atol=1e-14)
    assert np.array_equal(transform_points(p, t), transform_points(p, t[:3]))
    bad = t.copy()
    bad[3, 0] = 1
    with pytest.raises(MeshError, match=r"affine"):
        transform_points(p, bad)
    with pytest.raises(MeshError, match=r"shape \(4, 4\) or \(3, 4\)"):
        transform_points(p, np.eye(3))
    with pytest.raises(MeshError, match=r"points\[2, 1\] is nan"):
        q = p.copy()
        q[2, 1] = np.nan
        transform_points(q, t)


def test_merge_with_known_transforms_is_exact():
    # Deb's bottom scan: turned 180 degrees about x and mirrored in y; integer data keeps it exact
    top = RNG.integers(-50, 50, (30, 3)).astype(np.float64)
    bottom_true = RNG.integers(-50, 50, (20, 3)).astype(np.float64)
    turn = np.diag([1.0, -1.0, -1.0, 1.0])
    flip = np.diag([1.0, -1.0, 1.0, 1.0])
    shift = np.eye(4)
    shift[:3, 3] = [3, -4, 5]
    to_scanner = np.linalg.inv(shift @ flip @ turn)
    bottom_scan = transform_points(bottom_true, to_scanner)
    before = bottom_scan.copy()
    merged, mats = merge_scans([top, bottom_scan], [np.eye(4), shift @ flip @ turn])
    assert np.array_equal(merged, np.concatenate([top, bottom_true])) and np.array_equal(bottom_scan, before)
    assert np.array_equal(mats[1], shift @ flip @ turn)
    with pytest.raises(MeshError, match=r"2 scans but 1 transforms"):
        merge_scans([top, bottom_scan], [np.eye(4)])
    with pytest.raises(MeshError, match=r"scans\[1\] must have shape"):
        merge_scans([top, bottom_scan[:, :2]])


def test_merge_icp_recovers_a_small_rotation_of_the_bunny(data):
    bunny = read_points(data("terrain/pcl_bunny.pcd"))
    t = _rigid([4, -3, 5], [0.004, -0.003, 0.002])  # ~5 degrees and 5 mm on a 15 cm bunny
    part = bunny[::2]
    scan = transform_points(part, np.linalg.inv(t))
    merged, mats = merge_scans([bunny, scan], icp=True, icp_samples=150)
    assert np.allclose(mats[1], t, atol=1e-6)
    assert np.abs(merged[len(bunny) :] - part).max() < 1e-7
    # a rough initial guess plus ICP gives the same answer
    _, mats2 = merge_scans([bunny, scan], [np.eye(4), _rigid([2, -1, 2], [0.002, 0, 0])], icp=True)
    assert np.allclose(mats2[1], t, atol=1e-6)


def test_crop_against_brute_force():
    p = RNG.uniform(-1, 1, (200, 3))
    p[0] = [0.5, 0.5, 0.5]  # on the boundary: kept
    before = p.copy()
    for bounds in [((-0.5, None, -0.2), (0.5, 0.3, None)), (None, (0.5, 0.5, 0.5)), ((None, None, None), None)]:
        lo = [(-np.inf if v is None else v) for v in (bounds[0] or (None,) * 3)]
        hi = [(np.inf if v is None else v) for v in (bounds[1] or (None,) * 3)]
        want = [i for i in range(len(p)) if all(lo[d] <= p[i, d] <= hi[d] for d in range(3))]
        q, kept = crop(p, bounds)
        assert kept.tolist() == want and np.array_equal(q, p[want]) and kept.dtype == np.int64
    assert np.array_equal(p, before)
    with pytest.raises(MeshError, match=r"axis y: min 1.0 > max 0.0"):
        crop(p, ((0, 1, 0), (1, 0, 1)))
    with pytest.raises(MeshError, match=r"bounds\[0\]\[2\] must be a number"):
        crop(p, ((0, 1, "a"), None))


def test_remove_duplicates_against_brute_force():
    base = RNG.integers(0, 4, (120, 3)).astype(np.float64)  # many exact repeats
    base[5] = [-0.0, 1, 2]
    base[9] = [0.0, 1, 2]
    q, kept = remove_duplicates(base)
    seen, want = [], []
    for i, row in enumerate(base.tolist()):
        if row not in seen:  # list equality: -0.0 == 0.0
            seen.append(row)
            want.append(i)
    assert kept.tolist() == want and np.array_equal(q, base[want]) and 9 not in kept.tolist()

    jitter = RNG.uniform(0, 1, (300, 3))
    tol = 0.08
    q, kept = remove_duplicates(jitter, tol=tol)
    want = []
    for i in range(len(jitter)):
        if all(np.linalg.norm(jitter[i] - jitter[j]) > tol for j in want):
            want.append(i)
    assert kept.tolist() == want and len(want) < 300


def test_remove_outliers_against_brute_force():
    p = RNG.normal(size=(150, 3))
    p[[10, 70]] = [[9.0, 9, 9], [-8.0, 7, -9]]
    before = p.copy()
    q, kept = remove_outliers(p, k=5, std_ratio=2.0)
    d = np.linalg.norm(p[:, None] - p[None], axis=-1)
    np.fill_diagonal(d, np.inf)
    mean_k = np.sort(d, axis=1)[:, :5].mean(axis=1)
    want = np.flatnonzero(mean_k <= mean_k.mean() + 2.0 * mean_k.std(ddof=1))
    assert np.array_equal(kept, want) and 10 not in want and 70 not in want and np.array_equal(q, p[want])
    assert np.array_equal(p, before)
    with pytest.raises(MeshError, match=r"needs more than 8 points, got 8"):
        remove_outliers(p[:8])
