"""MinWarping template geometry (law of sines, DESIGN.md "Template")."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from vpr.holistic.scale_planes import minwarping_scales
from vpr.holistic.template import build_template


@pytest.fixture(scope="module")
def tmpl():
    return build_template(288, minwarping_scales())


def test_singular_columns_have_single_identity_entry(tmpl):
    for x in (0, 144):
        shift, plane = tmpl.entries(x)
        assert list(shift) == [0] and list(plane) == [4]


def test_shift_directions(tmpl):
    for x in range(1, 144):
        shift, _ = tmpl.entries(x)
        assert shift[0] == 0 and np.all(np.diff(shift) == 1)
    for x in range(145, 288):
        shift, _ = tmpl.entries(x)
        assert shift[0] == 0 and np.all(np.diff(shift) == -1)


def test_sigma_limit_and_planes(tmpl):
    s = minwarping_scales()
    assert np.all(tmpl.sigma <= s.max_threshold)
    assert np.array_equal(tmpl.plane, s.plane_of(tmpl.sigma))
    assert np.all(tmpl.rho >= 0)


@given(st.integers(1, 143), st.floats(0.5, 5.0))
def test_law_of_sines_matches_triangle(x, r):
    """For a landmark at distance r and bearing x from the movement direction, the entry at the
    true shift has sigma = r'/r with r' the distance from the moved position."""
    w = 288
    tmpl = build_template(w, minwarping_scales(max_threshold=1e9), rho_max=1e9)
    shift, _ = tmpl.entries(x)
    lo = tmpl.offsets[x]
    for e, y in enumerate(shift[:: max(1, len(shift) // 5)]):
        idx = lo + e * max(1, len(shift) // 5)
        xa, ya = 2 * np.pi * x / w, 2 * np.pi * y / w
        landmark = r * np.array([np.cos(xa), np.sin(xa)])
        d = tmpl.rho[idx] * r
        moved = np.array([d, 0.0])
        vec = landmark - moved
        assert np.hypot(*vec) == pytest.approx(tmpl.sigma[idx] * r, rel=1e-6)
        assert np.arctan2(vec[1], vec[0]) % (2 * np.pi) == pytest.approx((xa + ya) % (2 * np.pi), abs=1e-9)


def test_rho_range_restricts():
    full = build_template(96, minwarping_scales())
    narrow = build_template(96, minwarping_scales(), rho_min=0.0, rho_max=0.2)
    assert narrow.n_entries < full.n_entries
    assert np.all(narrow.rho <= 0.2)


@pytest.mark.parametrize("w", [3, 7, 0])
def test_bad_width(w):
    with pytest.raises(ValueError, match="width"):
        build_template(w, minwarping_scales())
