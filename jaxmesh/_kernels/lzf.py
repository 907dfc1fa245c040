"""LZF decoding (liblzf's format, as PCD ``binary_compressed`` point clouds use) for :func:`jaxmesh.io.lzf_decompress`.

Status codes: 0 done, 1 a literal run past the input, 2 output overrun, 3 a back
reference before the start, 4 a truncated back reference, 5 the output not filled.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def lzf_decode(src, out):
    """Decode LZF ``src (uint8)`` into ``out (uint8)``; returns ``(status, input offset)``, status 0 on success."""
    ip, op, n_in, n_out = 0, 0, len(src), len(out)
    while ip < n_in:
        at = ip
        ctrl = np.int64(src[ip])
        ip += 1
        if ctrl < 32:
            run = ctrl + 1
            if ip + run > n_in:
                return 1, at
            if op + run > n_out:
                return 2, at
            for k in range(run):
                out[op + k] = src[ip + k]
            ip += run
            op += run
        else:
            length = ctrl >> 5
            if length == 7:
                if ip >= n_in:
                    return 4, at
                length += np.int64(src[ip])
                ip += 1
            if ip >= n_in:
                return 4, at
            ref = op - (((ctrl & 31) << 8) | np.int64(src[ip])) - 1
            ip += 1
            length += 2
            if ref < 0:
                return 3, at
            if op + length > n_out:
                return 2, at
            for k in range(length):  # byte by byte: the source may overlap the bytes being written
                out[op + k] = out[ref + k]
            op += length
    if op != n_out:
        return 5, n_in
    return 0, n_in
