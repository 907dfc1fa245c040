"""Ctrl-C stops a long call (issue 23, part 3): the numba kernels run in resumable chunks, so a
SIGINT raised while one runs becomes a KeyboardInterrupt between two chunks; the caller's inputs
are left as they were and a later call gives the same result as a fresh one.

The interrupt comes from a timer thread (``_thread.interrupt_main``, the SIGINT handler's path);
each long call needs far more work than the generous cap on the wait (no timing is asserted
beyond that cap, which only tells a chunked kernel from one that runs to its end)."""

from __future__ import annotations

import _thread
import signal
import threading
import time

import numpy as np
import pytest

import jaxmesh
from jaxmesh import PSLG

SQUARE = PSLG(np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float), np.array([[0, 1], [1, 2], [2, 3], [3, 0]]))
#: Seconds between the interrupt and the KeyboardInterrupt that no chunked kernel comes near (a chunk
#: is ~0.1 s unloaded) and that the long calls below, run to their end, exceed many times over.
CAP = 20.0


def interrupted(call, delay: float = 0.5) -> float:
    """Run ``call()`` with a KeyboardInterrupt sent ``delay`` s in; the seconds from the interrupt to
    the exception (fails when the call ends first or raises nothing)."""
    sent = []

    def fire():
        sent.append(time.monotonic())
        _thread.interrupt_main()

    # Python's own handler, also where SIGINT came in ignored (a background job's)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(delay, fire)
    timer.start()
    try:
        call()
    except KeyboardInterrupt:
        return time.monotonic() - sent[0]
    finally:
        timer.cancel()
        timer.join()
        signal.signal(signal.SIGINT, previous)
    pytest.fail("the call ended before the interrupt")


def frozen_copy(arrays):
    return [np.array(a, copy=True) for a in arrays]


def assert_same_mesh(a, b):
    assert np.array_equal(a.points, b.points)
    assert np.array_equal(a.triangles, b.triangles)
    assert np.array_equal(a.segments, b.segments)


def test_refine_is_interrupted_and_leaves_its_input():
    mesh = jaxmesh.triangulate(SQUARE)
    before = frozen_copy([mesh.points, mesh.triangles, mesh.segments])
    small = jaxmesh.refine(mesh, max_area=1e-3, min_angle=30)  # compiled, and the reference
    # ~2.5e7 triangles: 20 s and more on this machine if the kernel ran to its end
    assert interrupted(lambda: jaxmesh.refine(mesh, max_area=4e-8, min_angle=30)) < CAP
    for a, b in zip(before, [mesh.points, mesh.triangles, mesh.segments]):
        assert np.array_equal(a, b)
    assert_same_mesh(jaxmesh.refine(mesh, max_area=1e-3, min_angle=30), small)


def test_triangulate_is_interrupted_and_leaves_its_input():
    vertices = np.array(SQUARE.vertices, copy=True)
    segments = np.array(SQUARE.segments, copy=True)
    vertices.flags.writeable = False
    small = jaxmesh.triangulate(vertices, segments, max_area=1e-3, min_angle=25)
    assert interrupted(lambda: jaxmesh.triangulate(vertices, segments, max_area=4e-8, min_angle=25)) < CAP
    assert np.array_equal(vertices, SQUARE.vertices) and np.array_equal(segments, SQUARE.segments)
    assert_same_mesh(jaxmesh.triangulate(vertices, segments, max_area=1e-3, min_angle=25), small)


def test_refine_with_a_sizing_function_is_interrupted():
    mesh = jaxmesh.triangulate(SQUARE)

    def size(p):  # fine everywhere: one long round
        return np.full(len(p), 3e-4)

    assert interrupted(lambda: jaxmesh.refine(mesh, size=size, min_angle=20)) < CAP
    out = jaxmesh.refine(mesh, size=lambda p: np.full(len(p), 0.05), min_angle=20)
    assert len(out.triangles) > 100


def box_surface():
    v = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return v, np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))], np.int64)


def test_tetrahedralize_is_interrupted_and_leaves_its_input():
    v, f = box_surface()
    v0, f0 = v.copy(), f.copy()
    small = jaxmesh.tetrahedralize((v, f), max_volume=1e-2, improve=False)
    # every kernel of the long call compiled first: a KeyboardInterrupt that lands in a finalizer
    # run by numba's compiler is swallowed by Python ("Exception ignored in ...")
    jaxmesh.tetrahedralize((v, f), max_volume=3e-4, improve=False)
    assert interrupted(lambda: jaxmesh.tetrahedralize((v, f), max_volume=1e-7, improve=False), delay=1.0) < CAP
    assert np.array_equal(v, v0) and np.array_equal(f, f0)
    again = jaxmesh.tetrahedralize((v, f), max_volume=1e-2, improve=False)
    assert np.array_equal(again.points, small.points) and np.array_equal(again.tets, small.tets)


def test_delaunay_3d_is_interrupted():
    from jaxmesh.tetrahedra.delaunay import delaunay_3d

    p = np.random.default_rng(0).random((2_000_000, 3))
    small = delaunay_3d(p[:1000])
    assert interrupted(lambda: delaunay_3d(p), delay=1.0) < CAP
    assert np.array_equal(delaunay_3d(p[:1000]), small)


def test_a_ctrl_c_that_numba_turned_into_a_system_error_is_a_keyboard_interrupt():
    from jaxmesh._interrupt import interruptible

    @interruptible
    def callback_interrupted():
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:  # as CPython reports an exception left set by a native callback
            raise SystemError("<function _numba_unpickle> returned a result with an exception set") from exc

    @interruptible
    def other_system_error():
        raise SystemError("something else")

    with pytest.raises(KeyboardInterrupt):
        callback_interrupted()
    with pytest.raises(SystemError, match="something else"):
        other_system_error()


def test_a_dropped_ctrl_c_is_raised_at_the_next_check_and_a_nested_call_keeps_it():
    from jaxmesh import _interrupt

    previous = signal.getsignal(signal.SIGINT)
    try:
        signal.signal(signal.SIGINT, signal.default_int_handler)

        @_interrupt.interruptible
        def inner():
            _interrupt.Deadline(None)  # a long call's start: inside another, the pending Ctrl-C stays
            return "inner done"

        @_interrupt.interruptible
        def outer():
            deadline = _interrupt.Deadline(None)
            try:  # a SIGINT whose KeyboardInterrupt got lost (as in a gc callback)
                signal.getsignal(signal.SIGINT)(signal.SIGINT, None)
            except KeyboardInterrupt:
                pass
            assert inner() == "inner done"
            deadline.expired()  # raises it again
            return "not interrupted"

        with pytest.raises(KeyboardInterrupt):
            outer()
        assert outer.__wrapped__ is not None
        # a fresh call forgets a Ctrl-C from before it
        _interrupt._PENDING.set()
        assert inner() == "inner done" and not _interrupt._PENDING.is_set()
    finally:
        signal.signal(signal.SIGINT, previous)


@pytest.mark.parametrize("chunk", [1, 7, 1000])
def test_delaunay_2d_in_chunks_is_the_one_call_triangulation(chunk):
    """The 2D insertion kernel paused every ``chunk`` points and resumed gives the triangulation of one
    call bit for bit (duplicates and collinear runs included: they pause mid-way too)."""
    from jaxmesh.triangulation import _insert_kernels as K
    from jaxmesh.triangulation import points as P

    rng = np.random.default_rng(chunk)
    xy = rng.random((3000, 2))
    xy[::4] = np.round(xy[::4] * 8) / 8  # duplicates and points on grid lines
    xs, ys = np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1])
    one = K.triangulate(xs, ys)
    got = P._insert_in_chunks(xs, ys, chunk)
    assert got[4] == one[4] == K.OK and got[2] == one[2]
    for a, b in ((got[0], one[0]), (got[1], one[1])):
        assert np.array_equal(a[: 3 * one[2]], b[: 3 * one[2]])
    assert np.array_equal(got[3], one[3])


def test_delaunay_2d_and_the_cdt_stop_at_the_chunk_after_a_ctrl_c(monkeypatch):
    """A Ctrl-C during the point insertion (here raised from inside the third chunk, as a SIGINT is seen
    when the kernel returns) ends jaxmesh.delaunay and triangulate there: no later chunk runs."""
    from jaxmesh.triangulation import _insert_kernels as K
    from jaxmesh.triangulation import points as P

    p = np.random.default_rng(0).random((20_000, 2))
    ref = jaxmesh.delaunay(p)
    calls, kernel = [], K.resume

    def resume(*args):
        calls.append(1)
        out = kernel(*args)
        if len(calls) == 3:
            _thread.interrupt_main()
        return out

    monkeypatch.setattr(P, "CHUNK", 1000)
    monkeypatch.setattr(P._k, "resume", resume)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        for call in (lambda: jaxmesh.delaunay(p), lambda: jaxmesh.triangulate(p, [[0, 1]])):
            calls.clear()
            with pytest.raises(KeyboardInterrupt):
                call()
            assert len(calls) == 3
    finally:
        signal.signal(signal.SIGINT, previous)
    monkeypatch.undo()
    assert np.array_equal(jaxmesh.delaunay(p), ref)


def test_a_ctrl_c_from_before_a_call_is_forgotten():
    from jaxmesh import _interrupt

    _interrupt._PENDING.set()  # as left by a KeyboardInterrupt the handler raised and the caller caught
    assert len(jaxmesh.triangulate(SQUARE, max_area=0.01).triangles) > 0
    assert not _interrupt._PENDING.is_set()


def test_insertion_order_in_steps_is_the_one_call_order_and_stops_at_a_ctrl_c(monkeypatch):
    from jaxmesh._kernels import order as O

    rng = np.random.default_rng(3)
    p = rng.random((5000, 2))
    p[::3] = np.round(p[::3] * 16) / 16  # equal keys: the sort must stay stable across steps
    for brio in (True, False):
        one = O.radix_argsort(*O.order_keys(p, O.HILBERT_BITS, O.BRIO_FIRST, O.BRIO_RATIO if brio else 0.0, 0x5EED))
        monkeypatch.setattr(O, "CHUNK", 700)
        assert np.array_equal(O.insertion_order(p, brio=brio), one)
        monkeypatch.undo()
    calls, kernel = [], O.keys_range

    def keys_range(*args):
        calls.append(1)
        kernel(*args)
        if len(calls) == 2:
            _thread.interrupt_main()

    monkeypatch.setattr(O, "CHUNK", 700)
    monkeypatch.setattr(O, "keys_range", keys_range)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            jaxmesh.delaunay(p)
    finally:
        signal.signal(signal.SIGINT, previous)
    assert len(calls) == 2
