"""Shared test fixtures: the real-data folder next to the checkout; the hypothesis profiles.

Hypothesis profiles (``JAXMESH_HYPOTHESIS_PROFILE``, default ``"deterministic"``):

- ``"deterministic"``: ``derandomize=True`` (the examples are a function of the test, so
  CI never fails at random, and nothing is replayed from a local ``.hypothesis`` database),
  no deadline, no timing health check, the reproduction blob printed on failure;
- ``"wide"``: random examples, for wide searches, ten times as many
  (``JAXMESH_HYPOTHESIS_SCALE`` times, see :func:`pytest_collection_modifyitems`).

A test's own ``@settings(...)`` overrides the profile only for the keys it names: the
``max_examples`` the test files name win over any profile, while ``derandomize``,
``deadline`` and ``print_blob``, which they do not name, come from the profile.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

# too_slow is the one health check that depends on the machine's speed: a loaded 2-core CI
# machine must not fail a test the code passes
settings.register_profile("deterministic", derandomize=True, deadline=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("wide", derandomize=False, deadline=None, print_blob=True, max_examples=1000)
#: The profile in force (the profile is loaded before the test modules are imported, so
#: their ``settings(...)`` objects inherit from it).
HYPOTHESIS_PROFILE = os.environ.get("JAXMESH_HYPOTHESIS_PROFILE", "deterministic")
settings.load_profile(HYPOTHESIS_PROFILE)
#: Under the "wide" profile, each test's own ``max_examples`` is multiplied by this.
WIDE_SCALE = int(os.environ.get("JAXMESH_HYPOTHESIS_SCALE", "10"))


def pytest_collection_modifyitems(config, items):
    """Under the "wide" profile, scale the ``max_examples`` a test names itself (the profile's
    own value reaches only the tests that name none). Hypothesis keeps a test's settings in
    ``_hypothesis_internal_use_settings`` and reads it when the test runs; without that
    attribute (another Hypothesis) the tests run with their own counts."""
    if HYPOTHESIS_PROFILE != "wide" or WIDE_SCALE == 1:
        return
    seen = set()
    for item in items:
        fn = getattr(getattr(item, "obj", None), "__func__", getattr(item, "obj", None))
        own = getattr(fn, "_hypothesis_internal_use_settings", None)
        if own is None or own is settings.default or id(fn) in seen or not hasattr(fn, "hypothesis"):
            continue  # not a hypothesis test, one with the profile's own settings, or done
        seen.add(id(fn))
        fn._hypothesis_internal_use_settings = settings(own, max_examples=own.max_examples * WIDE_SCALE)


ROOT = Path(__file__).resolve().parents[1]
#: ../shared/data beside the checkout (CI always has it; a user's clone may not).
DATA = Path(os.environ.get("JAXMESH_DATA", ROOT.parent / "shared" / "data"))


def data_file(relative: str) -> Path:
    """Path of a file in ../shared/data, skipping the test with a reason when it is absent."""
    path = DATA / relative
    if not path.exists():
        pytest.skip(f"shared data not available: {path} (tests that read ../shared/data skip in a plain clone)")
    return path


@pytest.fixture
def data():
    return data_file


def smooth_as_mesh(*args, **kw):
    """jaxmesh.smooth with array inputs given back as a mesh (tests that read ``out.points`` /
    ``out.triangles``); the return rule itself is tested in test_smooth.py and test_layout.py."""
    import jaxmesh

    res = jaxmesh.smooth(*args, **kw)
    if isinstance(args[0], (jaxmesh.TriMesh, jaxmesh.TetMesh)):
        return res
    pts, cells = res[0], res[1]
    mesh = (jaxmesh.TriMesh if cells.shape[1] == 3 else jaxmesh.TetMesh)(pts, cells)
    return (mesh, res[2]) if kw.get("return_info") else mesh
