"""parse_triangle_switches: Triangle's switch strings as triangulate keyword arguments.

Checked three ways: a table of strings with the exact expected dict (and the
errors, with the switch and position they must name); a hypothesis model that
builds a string from random switches with known meanings and compares the parse
with what it built; and Triangle itself (the ``triangle`` package), which must
give the same mesh for a string and for the string rebuilt from our parse.
"""

from __future__ import annotations

import string

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import jaxmesh
from jaxmesh.refinement.switches import IGNORED_SWITCHES, UNSUPPORTED_SWITCHES, parse_triangle_switches

EXAMPLES = [
    ("", {}),
    ("-", {}),
    ("p", {"pslg": True}),
    ("-p", {"pslg": True}),
    ("pq", {"pslg": True, "min_angle": 20.0}),
    ("-pq", {"pslg": True, "min_angle": 20.0}),
    ("pq33a0.01", {"pslg": True, "min_angle": 33.0, "max_area": 0.01}),
    ("pq33.5", {"pslg": True, "min_angle": 33.5}),
    ("q32.5", {"min_angle": 32.5}),
    ("q.5", {"min_angle": 0.5}),
    ("q30.", {"min_angle": 30.0}),
    ("q0", {"min_angle": 0.0}),
    ("pa.5", {"pslg": True, "max_area": 0.5}),
    ("pa", {"pslg": True, "region_area": True}),
    ("pa0.1a", {"pslg": True, "max_area": 0.1, "region_area": True}),
    ("paa0.1", {"pslg": True, "max_area": 0.1, "region_area": True}),
    ("a1e-3", {"max_area": 0.001}),
    ("a2.5e+2", {"max_area": 250.0}),
    ("a1e3q", {"max_area": 1000.0, "min_angle": 20.0}),
    ("pa1e", {"pslg": True, "max_area": 1.0}),  # 'e' (edge output) after the number, as in Triangle
    ("pq30e", {"pslg": True, "min_angle": 30.0}),
    ("pq30a0.01e", {"pslg": True, "min_angle": 30.0, "max_area": 0.01}),
    ("pD", {"pslg": True, "conforming": True}),
    ("pL", {"pslg": True, "conforming": True}),
    ("pY", {"pslg": True, "boundary_steiner": False}),
    ("pYY", {"pslg": True, "boundary_steiner": False}),
    ("pS", {"pslg": True, "max_steiner": 0}),
    ("pqS100", {"pslg": True, "min_angle": 20.0, "max_steiner": 100}),
    ("pS007", {"pslg": True, "max_steiner": 7}),
    ("r", {"refine": True}),
    ("rpq25", {"refine": True, "pslg": True, "min_angle": 25.0}),
    ("pc", {"pslg": True, "convex_hull": True}),
    ("pO", {"pslg": True, "ignore_holes": True}),
    ("pA", {"pslg": True}),
    ("pzAjenvgBPNEIXiFlCQVVV", {"pslg": True}),
    ("pq30q30", {"pslg": True, "min_angle": 30.0}),  # repeated with the same value: harmless
    ("pp", {"pslg": True}),
    ("-p -q30 -a0.1", {"pslg": True, "min_angle": 30.0, "max_area": 0.1}),
    ("  pq  ", {"pslg": True, "min_angle": 20.0}),
    ("pzq28.6a0.25DYS50cAQ", {
        "pslg": True, "min_angle": 28.6, "max_area": 0.25, "conforming": True, "boundary_steiner": False,
        "max_steiner": 50, "convex_hull": True,
    }),
]


@pytest.mark.parametrize("s, expected", EXAMPLES)
def test_examples(s, expected):
    got = parse_triangle_switches(s)
    assert got == expected
    for key in ("min_angle", "max_area"):
        if key in got:
            assert type(got[key]) is float
    if "max_steiner" in got:
        assert type(got["max_steiner"]) is int


def test_input_not_mutated_and_fresh_dicts():
    a = parse_triangle_switches("pq")
    a["min_angle"] = 1.0
    assert parse_triangle_switches("pq") == {"pslg": True, "min_angle": 20.0}


# (string, pieces the message must contain)
ERRORS = [
    ("pk", ["'k' at position 1"]),
    ("pqk", ["'k' at position 2"]),
    ("-pq30k", ["'k' at position 5"]),
    ("pkxq", ["'k' at position 1", "'x' at position 2"]),
    ("pu", ["'u' at position 1", "size="]),
    ("po2", ["'o2' at position 1", "second-order"]),
    ("po", ["'o' at position 1"]),
    ("pw", ["'w' at position 1"]),
    ("pW", ["'W' at position 1"]),
    ("ps", ["'s' at position 1"]),
    ("pU", ["'U' at position 1"]),
    ("ph", ["'h' at position 1"]),
    ("p?", ["'?' at position 1"]),
    ("puo2kw", ["'u' at position 1", "'o2' at position 2", "'k' at position 4", "'w' at position 5"]),
    ("p--q", ["'-' at position 2"]),
    ("p,q", ["',' at position 1"]),
    ("pq3.3.3", ["'3.3.3'", "'q' at position 1"]),
    ("q.", ["'.'", "'q' at position 0"]),
    ("a.", ["'.'", "'a' at position 0"]),
    ("pa..5", ["'..5'"]),
    ("a1e-", ["'1e-'"]),
    ("a1e+q", ["'1e+'"]),
    ("pa0", ["'0'", "> 0"]),
    ("pa0.0", ["'0.0'", "> 0"]),
    ("a1e-999", ["> 0"]),
    ("a1e999", ["'1e999'", "inf"]),
    ("pS1.5", ["'1.5'", "'S' at position 1"]),
    ("p30", ["'30' at position 1", "follows no"]),
    ("p.5", ["'.5' at position 1"]),
    ("pq30 5", ["'5' at position 5"]),
    ("pq30q20", ["min_angle=20.0", "min_angle=30.0", "position 4", "position 1"]),
    ("a0.1a0.2", ["max_area"]),
    ("S5S6", ["max_steiner"]),
]


@pytest.mark.parametrize("s, pieces", ERRORS)
def test_errors(s, pieces):
    with pytest.raises(jaxmesh.MeshError) as err:
        parse_triangle_switches(s)
    message = str(err.value)
    assert repr(s) in message
    for piece in pieces:
        assert piece in message


@pytest.mark.parametrize("bad", [None, 30, b"pq", ["p"]])
def test_not_a_string(bad):
    with pytest.raises(jaxmesh.MeshError, match="str"):
        parse_triangle_switches(bad)


def test_meshError_is_value_error():
    with pytest.raises(ValueError):
        parse_triangle_switches("pk")


@pytest.mark.parametrize("c", sorted(IGNORED_SWITCHES))
def test_each_ignored_switch_is_accepted(c):
    assert parse_triangle_switches("p" + c) == {"pslg": True}


@pytest.mark.parametrize("c", sorted(UNSUPPORTED_SWITCHES))
def test_each_unsupported_switch_is_named(c):
    with pytest.raises(jaxmesh.MeshError, match=f"'{c}' at position 1"):
        parse_triangle_switches("p" + c)


KNOWN = set("prqaDLYScO") | set(IGNORED_SWITCHES)


@pytest.mark.parametrize("c", sorted(set(string.printable) - KNOWN - set(string.whitespace) - set("-.0123456789")))
def test_every_other_character_is_refused(c):
    with pytest.raises(jaxmesh.MeshError, match="position 2"):
        parse_triangle_switches("pq" + c)


# --- model: build a string from switches with known meanings ------------------------------------

_FLAG_TOKENS = {"p": ("pslg", True), "r": ("refine", True), "c": ("convex_hull", True), "D": ("conforming", True),
                "O": ("ignore_holes", True), "Y": ("boundary_steiner", False)}

_number = st.one_of(
    st.integers(0, 10**6).map(str),
    st.tuples(st.integers(0, 999), st.integers(0, 99999)).map(lambda t: f"{t[0]}.{t[1]}"),
    st.integers(1, 99999).map(lambda k: f".{k}"),
    st.tuples(st.integers(1, 99), st.integers(-30, 30)).map(lambda t: f"{t[0]}e{t[1]:+d}"),
)


@st.composite
def switch_strings(draw):
    tokens, expected = [], {}
    for kind in draw(st.lists(st.sampled_from(["flag", "ignored", "q", "a", "abare", "S"]), max_size=12)):
        if kind == "flag":
            c = draw(st.sampled_from(sorted(_FLAG_TOKENS)))
            key, value = _FLAG_TOKENS[c]
            tokens.append(c)
            expected[key] = value
        elif kind == "ignored":
            tokens.append(draw(st.sampled_from(sorted(IGNORED_SWITCHES))))
        elif kind == "q" and "min_angle" not in expected:
            num = draw(st.one_of(st.just(""), _number))
            tokens.append("q" + num)
            expected["min_angle"] = float(num) if num else 20.0
        elif kind == "a" and "max_area" not in expected:
            num = draw(_number.filter(lambda t: float(t) > 0))
            tokens.append("a" + num)
            expected["max_area"] = float(num)
        elif kind == "abare":
            tokens.append("a")
            expected["region_area"] = True
        elif kind == "S" and "max_steiner" not in expected:
            k = draw(st.one_of(st.none(), st.integers(0, 10**9)))
            tokens.append("S" + ("" if k is None else str(k)))
            expected["max_steiner"] = 0 if k is None else k
    dash = draw(st.booleans())
    spaced = draw(st.booleans())
    text = (" -" if spaced else "").join(tokens)
    return ("-" if dash else "") + text, expected


@settings(max_examples=200, deadline=None)
@given(switch_strings())
def test_model(case):
    s, expected = case
    assert parse_triangle_switches(s) == expected


@settings(max_examples=200, deadline=None)
@given(st.text(alphabet=sorted(KNOWN | set("0123456789.-e+ kxuo2")), max_size=16))
def test_fuzz_returns_dict_or_mesh_error(s):
    try:
        out = parse_triangle_switches(s)
    except jaxmesh.MeshError as err:
        assert repr(s) in str(err)
    else:
        assert set(out) <= {"pslg", "refine", "min_angle", "max_area", "region_area", "conforming",
                            "boundary_steiner", "max_steiner", "convex_hull", "ignore_holes"}


# --- Triangle reads the same string the same way ------------------------------------------------


def _canonical(d: dict) -> str:
    """A Triangle switch string for a parsed dict, numbers written plainly (no exponent)."""
    s = "Q"
    s += "p" if d.get("pslg") else ""
    s += f"q{d['min_angle']:.10f}" if "min_angle" in d else ""
    s += f"a{d['max_area']:.10f}" if "max_area" in d else ""
    s += "a" if d.get("region_area") else ""
    s += "D" if d.get("conforming") else ""
    s += "Y" if d.get("boundary_steiner") is False else ""
    s += f"S{d['max_steiner']}" if "max_steiner" in d else ""
    s += "c" if d.get("convex_hull") else ""
    s += "O" if d.get("ignore_holes") else ""
    return s


def _square_with_hole():
    outer = [[0, 0], [3, 0], [3, 2], [0, 2]]
    inner = [[1, 0.5], [2, 0.7], [1.6, 1.5]]
    v = np.array(outer + inner, float)
    seg = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 4]])
    regions = np.array([[0.2, 0.2, 1.0, 0.05]])
    return dict(vertices=v, segments=seg, holes=np.array([[1.5, 0.9]]), regions=regions)


@pytest.mark.parametrize("s", ["pq", "pq33a0.01", "pa.5", "pq25.5a0.1", "pqS20", "pS", "pYq30", "pqa", "pDa0.2",
                               "pca0.1", "pOq", "-pq28.5", "pzq30a0.02eQ"])
def test_triangle_reads_it_the_same(s):
    triangle = pytest.importorskip("triangle")
    d = parse_triangle_switches(s)
    raw = _square_with_hole()
    a = triangle.triangulate(raw, s + "Q")
    b = triangle.triangulate(_square_with_hole(), _canonical(d))
    assert np.array_equal(a["vertices"], b["vertices"])
    assert np.array_equal(a["triangles"], b["triangles"])
