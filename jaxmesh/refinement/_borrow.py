"""Borrowed array views for hot numba loops: the same data without a reference count.

numba keeps a NumPy array alive through its *meminfo*, a reference count it
increments and decrements with locked (atomic) instructions, out of line
(``NRT_incref`` / ``NRT_decref``), whenever an array value is bound to a new
variable: every array handed to a helper, inlined or not, costs a pair of them,
and numba's pruning of the pairs gives up across loops. Measured with ``perf``
on the refinement of a 1.5M-triangle annulus: about a third of the kernel's
samples sat in those two functions.

:func:`borrowed` returns a view of an array whose meminfo is NULL: the reference
count functions return at once for it. It does not keep the data alive, so the
owner (the caller's array) must outlive every use of the view, and the view must
never be returned, stored in another array, or otherwise outlive the call.
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic


@intrinsic
def borrowed(typingctx, arr):
    """``arr`` as a view without a reference count (see the module docstring)."""
    if not isinstance(arr, types.Array):
        return None

    def codegen(context, builder, sig, args):
        src = context.make_array(arr)(context, builder, value=args[0])
        dst = context.make_array(arr)(context, builder)
        dst.meminfo = cgutils.get_null_value(dst.meminfo.type)
        dst.parent = cgutils.get_null_value(dst.parent.type)
        dst.nitems = src.nitems
        dst.itemsize = src.itemsize
        dst.data = src.data
        dst.shape = src.shape
        dst.strides = src.strides
        return dst._getvalue()

    return arr(arr), codegen


@intrinsic
def prefetch_row(typingctx, arr, i):
    """Ask the CPU to bring row ``i`` of the 2D C-contiguous ``arr`` into the cache (a hint:
    no effect on results, no fault for any ``i``). The refinement queue pops triangles that
    were pushed long before: their rows are cold, and loading them was the largest single
    cost of the loop (perf), so the next entry's rows are asked for one pop ahead."""
    if not isinstance(arr, types.Array) or arr.ndim != 2 or not isinstance(i, types.Integer):
        return None

    def codegen(context, builder, sig, args):
        aryty, ity = sig.args
        ary = context.make_array(aryty)(context, builder, value=args[0])
        idx = context.cast(builder, args[1], ity, types.intp)
        stride = cgutils.unpack_tuple(builder, ary.strides)[0]
        base = builder.ptrtoint(ary.data, cgutils.intp_t)
        addr = builder.add(base, builder.mul(idx, stride))
        i8p = ir.IntType(8).as_pointer()
        ptr = builder.inttoptr(addr, i8p)
        i32 = ir.IntType(32)
        fnty = ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.prefetch.p0")
        builder.call(fn, [ptr, i32(0), i32(3), i32(1)])  # read, keep in all levels, data cache
        return context.get_dummy_value()

    return types.void(arr, i), codegen
