"""A check of an ASCII DXF file's group-code / value pairs before ezdxf reads it, naming the bad line.

ezdxf refuses some damage with a message that names a line near it, accepts other damage (``nan``, ``inf``
coordinates) and fails on the rest with errors of its own; this walk finds the first bad pair itself: a group code
that is not an integer, a file that ends after a group code, a coordinate or other floating-point value (group
codes 10-59, 110-149, 210-239, 460-469, 1010-1059) that is not a finite number.
"""

from __future__ import annotations

import math
import re

from ._common import fail

__all__ = ["check_dxf_text", "section_line"]

_BINARY = b"AutoCAD Binary DXF"
_CODE = re.compile(r"-?[0-9]+")
_FLOAT_CODES = ((10, 59), (110, 149), (210, 239), (460, 469), (1010, 1059))


def _is_float_code(code: int) -> bool:
    return any(lo <= code <= hi for lo, hi in _FLOAT_CODES)


def check_dxf_text(data: bytes) -> list[str] | None:
    """The lines of an ASCII DXF (None for a binary DXF, left to ezdxf) after checking every pair."""
    if data.startswith(_BINARY):
        return None
    lines = data.decode("latin-1").splitlines()  # latin-1: no non-ASCII digit reads as a number
    if not any(line.strip() for line in lines):
        raise fail("empty file: a DXF file is pairs of lines, a group code and a value", 1)
    n = len(lines)
    for i in range(0, n, 2):
        code = lines[i].strip()
        if not _CODE.fullmatch(code):
            raise fail(f"group code {code[:40]!r} is not an integer (a DXF file is pairs of lines: code, value)", i + 1)
        if i + 1 >= n:
            raise fail(f"the file ends after group code {code}, before its value", i + 1)
        c = int(code)
        if _is_float_code(c):
            value = lines[i + 1].strip()
            try:
                x = float(value)
            except ValueError:
                raise fail(f"group code {c} needs a number, got {value[:40]!r}", i + 2) from None
            if not math.isfinite(x):
                raise fail(f"group code {c} has the value {value!r}: coordinates must be finite", i + 2)
        if c == 0 and lines[i + 1].strip() == "EOF":
            return lines
    return lines


def section_line(lines: list[str] | None, name: str) -> int:
    """The line of ``name``'s section header (``2`` / ``name`` after ``0`` / ``SECTION``), else 1."""
    for i in range(0, len(lines or ()) - 1, 2):
        if lines[i].strip() == "2" and lines[i + 1].strip().upper() == name:
            return i + 2
    return 1
