"""Indices into the edge-collapse kernels' counter array ``cnt`` (int64) and float state ``fst``,
their status codes, and the placement modes (the same values as :mod:`..quadrics`' ``PLACE_*``)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


# counters (cnt, int64)
C_HEAP = 0
C_SCANNED = 1  # rest entries scanned by refills
C_FACES = 2
C_ROUND = 3
C_STAMP = 4
C_VFEND = 5
C_COLLAPSES = 6
C_REJ_LINK = 7
C_REJ_GEOM = 8
C_STALE = 9
C_NDIRTY = 10
C_VFCOMPACT = 11
C_REST = 12  # entries in the queue's buckets
C_PENALISED = 13
C_PENDING = 14  # run_rounds stopped with a re-cost pending
C_SPOS = 15  # the queue's sorted run: next entry
C_SLEN = 16  # the queue's sorted run: its end
C_FREE = 17  # the queue's first free block (-1: none)
C_NFREE = 18  # the queue's free blocks
C_BUCKET = 19  # the queue's current bucket
N_COUNTERS = 20
# float state (fst, float64)
F_MAXERR2 = 0  # largest cost / W of a performed collapse (normalised units squared)
F_MAXCOST = 1
F_T = 2  # (unused)
N_FSTATE = 3

# round status
S_TARGET = 0
S_BUDGET = 1
S_EMPTY = 2

# placement modes (same values as quadrics.PLACE_*)
_OPT = 0
_AT_U = 1
_AT_V = 2
_FORBID = 3


S_ROOM = 3  # the queue arrays need room (the caller grows them and calls again)
S_CHECK = 4  # a progress checkpoint was passed
S_CAP = 5  # the round cap was reached


# The kernels' state, grouped: the Python side builds these once (the queue again after it
# grows) and every kernel call takes them instead of dozens of arrays.
class Mesh(NamedTuple):
    """``V (n, 3) float64`` normalised positions, ``F (m, 3) int64`` faces (rewritten as vertices
    merge), ``N0 (m, 3)`` input face normals, ``falive (m,) uint8``, ``fbits (m,) uint8`` (bit k:
    face edge k is a constraint edge)."""

    V: np.ndarray
    F: np.ndarray
    N0: np.ndarray
    falive: np.ndarray
    fbits: np.ndarray


class Vertices(NamedTuple):
    """``Q (n, 11)`` quadrics, ``alive``, ``ver`` (bumped when a vertex's edges must be re-costed),
    ``vclass`` (0 free, 1 on a line, 2 held), ``vbound``, ``parent``, ``moved``."""

    Q: np.ndarray
    alive: np.ndarray
    ver: np.ndarray
    vclass: np.ndarray
    vbound: np.ndarray
    parent: np.ndarray
    moved: np.ndarray


class Incidence(NamedTuple):
    """Vertex -> face lists ``vf_data[vf_start[v] : vf_start[v] + vf_count[v]]``."""

    vf_start: np.ndarray
    vf_count: np.ndarray
    vf_data: np.ndarray


class Queue(NamedTuple):
    """The queue (see :mod:`._queue`), rows (cost, uv, tag) as int64 triples (the cost's bits;
    each ``*f`` is the float64 view of the array before it, the same memory): the heap ``h`` and
    the sorted run ``s`` (one length), the bucket blocks' pool ``p`` (``BLOCK`` rows a block),
    ``blk`` (each block's successor and fill) and ``bkt`` (each bucket's first and last block)."""

    h: np.ndarray
    hf: np.ndarray
    s: np.ndarray
    sf: np.ndarray
    p: np.ndarray
    pf: np.ndarray
    blk: np.ndarray
    bkt: np.ndarray


class Scratch(NamedTuple):
    """Per-vertex scratch: ``marks``, ``held``, ``flag``, ``dirty``, ``blocked``, ``dirty_list``."""

    marks: np.ndarray
    held: np.ndarray
    flag: np.ndarray
    dirty: np.ndarray
    blocked: np.ndarray
    dirty_list: np.ndarray


class Limits(NamedTuple):
    """What a collapse may do: the face target, the largest error (normalised, squared), the
    cosine of the largest normal turn, the quality floor and shape threshold, end-point placement
    only, and ``plain`` (no boundary and no flagged edge, ever)."""

    target_faces: int
    max_err2: float
    min_cos: float
    min_quality: float
    shape_threshold: float
    endpoints_only: bool
    plain: bool
