"""Malformed files (issue 23, part 4): every reader, every kind of damage, one ``MeshError`` naming file and place.

The corpus is ``tests/malformed/`` (written by ``tests/malformed/make_corpus.py``, committed), its expected
outcomes ``tests/malformed/expected.json``. Each case must either parse with the expected counts (the valid files,
also with ``\\r\\n``, ``\\r`` and mixed line ends) or raise :class:`jaxmesh.MeshError` whose message starts with the
path and the line (``<path>, line L: ...``) or the byte offset (``<path>: ... (at byte offset B)``) the table gives, never an
exception from inside NumPy, meshio, ezdxf, Pillow or numba, never a ``MemoryError``; and within a time cap (a hang
guard, not a timing assertion). Headers that claim about 10^12 items are also refused with little memory allocated.
"""

from __future__ import annotations

import importlib.util
import json
import signal
import tracemalloc
import warnings
from pathlib import Path

import numpy as np
import pytest

import jaxmesh
from jaxmesh import MeshError
from jaxmesh.io import read_heightfield, read_points
from jaxmesh.io import tetgen_formats as tg
from jaxmesh.io import triangle_formats as tf
from jaxmesh.optimal import read_voronoi

CORPUS = Path(__file__).resolve().parent / "malformed"
CASES = json.loads((CORPUS / "expected.json").read_text())

READERS = {
    "read": jaxmesh.read,
    "read_pslg": jaxmesh.read_pslg,
    "read_node": tf.read_node,
    "read_edge": tf.read_edge,
    "read_area": tf.read_area,
    "read_neigh": tf.read_neigh,
    "read_voronoi": read_voronoi,
    "read_node3": tg.read_node3,
    "read_face": tg.read_face,
    "read_neigh3": tg.read_neigh3,
    "read_heightfield": read_heightfield,
    "read_points": read_points,
}

#: exception types that mean a reader crashed inside a library instead of checking its input
_CRASHES = (MemoryError, IndexError, KeyError, TypeError, AttributeError, ZeroDivisionError, RecursionError,
            OverflowError, UnicodeError, AssertionError, StopIteration, SystemExit, KeyboardInterrupt)
_CAP_S = 30  # a hang guard
_MESHIO = (".vtu", ".vtk", ".msh", ".mesh")


class _Hang(Exception):
    pass


def _alarm(signum, frame):
    raise _Hang(f"the reader ran for more than {_CAP_S} s")


def _counts(result) -> dict:
    """The counts a case's ``parses`` entry may name."""
    if isinstance(result, jaxmesh.TriMesh):
        return {"points": len(result.points), "triangles": len(result.triangles), "segments": len(result.segments)}
    if isinstance(result, jaxmesh.TetMesh):
        return {"points": len(result.points), "tets": len(result.tets)}
    if isinstance(result, jaxmesh.PSLG):
        return {"points": len(result.vertices), "segments": len(result.segments), "holes": len(result.holes)}
    if hasattr(result, "facets") and hasattr(result, "points"):  # a PLC
        return {"points": len(result.points), "facets": len(result.facets)}
    if hasattr(result, "heights"):
        return {"shape": list(result.heights.shape)}
    if isinstance(result, tuple) and len(result) == 3 and result[2] is not None and np.ndim(result[2]) == 2:
        return {"points": len(result[0]), "edges": len(result[1])}  # read_voronoi
    first = result[0] if isinstance(result, tuple) else result
    return {"rows": len(first)}


def _path(case, tmp_path) -> Path:
    if case["kind"] == "missing":
        return tmp_path / Path(case["file"]).name
    if case["kind"] == "directory":
        p = tmp_path / Path(case["file"]).name
        p.mkdir()
        return p
    return CORPUS / case["file"]


def _run(reader, path, huge: bool):
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(_CAP_S)
    if huge:
        tracemalloc.start()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return reader(path), None
    except BaseException as e:  # noqa: BLE001  (the test inspects whatever comes out)
        return None, e
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
        if huge:
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            assert peak < 64 * 2**20, f"refusing a huge header allocated {peak / 2**20:.0f} MiB"


def _chain(e: BaseException):
    """The exception and those a traceback would show with it (causes, unsuppressed contexts)."""
    seen = 0
    while e is not None and seen < 10:
        yield e
        e, seen = (e.__cause__ if e.__cause__ is not None else None if e.__suppress_context__ else e.__context__), seen + 1


def _needs(case):
    if case["file"].endswith(".dxf") and importlib.util.find_spec("ezdxf") is None:
        pytest.skip("ezdxf is not installed")
    if case["file"].endswith((".png", ".tif")) and importlib.util.find_spec("PIL") is None:
        pytest.skip("Pillow is not installed")


@pytest.mark.parametrize("case", CASES, ids=[c["id"] for c in CASES])
def test_malformed_case(case, tmp_path):
    _needs(case)
    path = _path(case, tmp_path)
    result, error = _run(READERS[case["reader"]], path, case.get("huge", False))
    if "parses" in case:
        assert error is None, f"{type(error).__name__}: {error}"
        got = _counts(result)
        assert {k: got.get(k) for k in case["parses"]} == case["parses"]
        return
    assert error is not None, f"no error; read {_counts(result)}"
    assert isinstance(error, MeshError), f"{type(error).__name__}: {error}"
    # meshio's error stays the documented __cause__ of a MeshError about a file meshio could not read (the
    # checks before meshio catch the cases here); anywhere else a crash inside is a bug, a MemoryError always
    chain = list(_chain(error))
    if Path(case["file"]).suffix in _MESHIO:
        chain = chain[:1] + [c for c in chain[1:] if isinstance(c, MemoryError)]
    crashes = [type(c).__name__ for c in chain if isinstance(c, _CRASHES)]
    assert not crashes, f"a library crashed inside: {crashes}: {error}"
    message = str(error)
    named = str(CORPUS / case["names"]) if "names" in case else str(path)
    want = case["error"]
    if "line" in want:
        assert message.startswith(f"{named}, line {want['line']}: "), message
        assert error.line == want["line"] and error.path == named
    elif "offset" in want:
        assert message.startswith(f"{named}: ") and message.endswith(f" (at byte offset {want['offset']})"), message
        assert error.offset == want["offset"] and error.path == named
    else:  # a missing file or a directory (the error may name the other half of a pair): no line to name
        assert message.startswith(f"{path.parent}{'/'}"), message
        assert isinstance(error, OSError)


def test_missing_and_directory_are_also_os_errors(tmp_path):
    """The MeshError for a missing file is a FileNotFoundError too (and a directory an IsADirectoryError)."""
    with pytest.raises(FileNotFoundError):
        jaxmesh.read(tmp_path / "nope.off")
    (tmp_path / "d.obj").mkdir()
    with pytest.raises(IsADirectoryError):
        jaxmesh.read(tmp_path / "d.obj")


def test_corpus_is_what_make_corpus_writes(tmp_path):
    """The committed corpus is reproducible: make_corpus.py writes exactly these files and this table."""
    spec = importlib.util.spec_from_file_location("make_corpus", CORPUS / "make_corpus.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    mod.write(tmp_path)
    made = {p.relative_to(tmp_path).as_posix(): p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    have = {p.relative_to(CORPUS).as_posix(): p.read_bytes() for p in CORPUS.rglob("*")
            if p.is_file() and p.name != "make_corpus.py" and "__pycache__" not in p.parts}
    assert sorted(made) == sorted(have)
    assert all(made[k] == have[k] for k in made)
    assert sum(map(len, have.values())) < 300_000


def test_every_format_is_covered():
    """Every extension jaxmesh.read knows, and every height-field / point-cloud extension, has cases."""
    exts = {Path(c["file"]).suffix for c in CASES}
    from jaxmesh.io.dispatch import EXTENSIONS

    assert set(EXTENSIONS) <= exts, set(EXTENSIONS) - exts
    assert {".asc", ".png", ".tif", ".pcd", ".npy", ".xyz", ".edge", ".area", ".neigh", ".face"} <= exts


_VALID = [c for c in CASES if c["id"].endswith("-valid")]


def _mutations(data: bytes, seed: int, n: int):
    """``n`` damaged copies of ``data``: cut, bytes changed, deleted, doubled or inserted (seeded, reproducible)."""
    import random

    rng = random.Random(seed)
    for _ in range(n):
        d = bytearray(data)
        op = rng.randrange(5)
        i = rng.randrange(len(d))
        if op == 0:
            d = d[:i]
        elif op == 1:
            for _ in range(rng.randint(1, 3)):
                d[rng.randrange(len(d))] = rng.randrange(256)
        elif op == 2:
            del d[i : i + rng.randint(1, 8)]
        elif op == 3:
            d[i:i] = d[i : i + rng.randint(1, 20)]
        else:
            d[i:i] = rng.choice([b"nan", b"-1", b"99", b"1e999", b"\r", b"\n", b" x ", b"0", b"\x00"])
        yield bytes(d)


@pytest.mark.parametrize("case", _VALID, ids=[c["id"] for c in _VALID])
def test_damaged_copies_parse_or_raise_a_located_mesh_error(case, tmp_path):
    """Random damage to each valid file: the reader parses it or raises a MeshError naming the file (and, for
    jaxmesh's own parsers, the line or byte offset); never another exception, never a hang."""
    _needs(case)
    src = CORPUS / case["file"]
    stem = src.name.split(".")[0]
    for sibling in src.parent.glob(stem + ".*"):
        if sibling != src:
            (tmp_path / sibling.name).write_bytes(sibling.read_bytes())
    path = tmp_path / src.name
    for k, data in enumerate(_mutations(src.read_bytes(), seed=23 + len(case["id"]), n=20)):
        path.write_bytes(data)
        _, error = _run(READERS[case["reader"]], path, False)
        if error is None:
            continue
        assert isinstance(error, MeshError), f"copy {k}: {type(error).__name__}: {error}"
        assert str(error).startswith(f"{path}"), f"copy {k}: {error}"
        if path.suffix not in _MESHIO:  # meshio's own header parsing may still fail without a line
            located = str(error).startswith(f"{path}, line ") or "(at byte offset " in str(error)
            assert located, f"copy {k}: {error}"
            chain = [type(c).__name__ for c in list(_chain(error))[1:] if isinstance(c, _CRASHES)]
            assert not chain, f"copy {k}: {chain}: {error}"
