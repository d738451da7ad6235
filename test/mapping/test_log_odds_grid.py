"""LogOddsGrid: free cells along each beam, occupied at the hit, growth, gmapping's trinary output."""
import numpy as np
import pytest

from project4.mapping.log_odds_grid import LogOddsGrid
from project4.testing import seeded_rng


def test_single_beam_marks_free_cells_then_the_hit():
    g = LogOddsGrid(0.1, (0.0, 0.0, 2.0, 1.0), lo_occ=0.9, lo_free=-0.4)
    g.integrate((0.05, 0.55), np.array([[1.55, 0.55]]), np.array([True]))
    row = g.logodds[5]
    np.testing.assert_allclose(row[:15], -0.4, atol=1e-6)    # cells 0..14 crossed once each
    assert row[15] == pytest.approx(0.9)                      # hit cell
    np.testing.assert_array_equal(row[16:], 0.0)              # beyond the hit: untouched
    assert g.visits[5, :16].tolist() == [1] * 16 and g.hits[5, 15] == 1
    assert np.count_nonzero(g.logodds) == 16                  # other rows untouched


def test_no_return_beam_clears_its_end_cell_and_marks_no_hit():
    g = LogOddsGrid(0.1, (0.0, 0.0, 2.0, 1.0))
    g.integrate((0.05, 0.55), np.array([[1.55, 0.55]]), np.array([False]))
    assert g.hits.sum() == 0 and g.logodds[5, 15] < 0 and g.visits[5, :16].sum() == 16


def test_many_beams_vectorized_match_a_per_beam_loop():
    rng = seeded_rng(0)
    ends = rng.uniform(-3, 3, (200, 2))
    hit = rng.random(200) < 0.7
    one = LogOddsGrid(0.05, (-4, -4, 4, 4))
    one.integrate((0.1, -0.2), ends, hit)
    loop = LogOddsGrid(0.05, (-4, -4, 4, 4))
    for e, h in zip(ends, hit):
        loop.integrate((0.1, -0.2), e[None], np.array([h]))
    np.testing.assert_array_equal(one.visits, loop.visits)
    np.testing.assert_array_equal(one.hits, loop.hits)


def test_log_odds_are_clamped():
    g = LogOddsGrid(0.1, (0, 0, 1, 1), lo_occ=1.0, lo_max=2.5)
    for _ in range(10):
        g.integrate((0.05, 0.05), np.array([[0.55, 0.05]]), np.array([True]))
    assert g.logodds[0, 5] == pytest.approx(2.5)


def test_grows_to_fit_and_keeps_old_cells_in_place():
    g = LogOddsGrid(0.1, (0, 0, 1, 1))
    g.integrate((0.55, 0.55), np.array([[0.85, 0.55]]), np.array([True]))
    before = g.to_occupancy_map()
    wall_xy = before.cell_to_world(*np.nonzero(before.occupied)[::-1])
    g.integrate((0.55, 0.55), np.array([[-2.0, 3.0]]), np.array([True]))
    assert g.origin[0] <= -2.0 and g.origin[1] <= 0 and g.shape[0] * 0.1 >= 3.0
    after = g.to_occupancy_map()
    i, j = after.world_to_cell(*wall_xy)
    assert after.occupied[j, i].all()
    mx, my = g.hit_means()
    ci, cj = g.world_to_cell([0.85, 0.55])
    assert (mx[cj, ci], my[cj, ci]) == pytest.approx((0.85, 0.55))     # the mean hit point moved with its cell


def test_trinary_map_follows_occ_thresh():
    g = LogOddsGrid(0.1, (0, 0, 1, 1))
    g.integrate((0.05, 0.05), np.array([[0.55, 0.05]]), np.array([True]))    # cell 5 hit once
    for _ in range(3):
        g.integrate((0.05, 0.05), np.array([[0.95, 0.05]]), np.array([True]))  # crosses cell 5 three times
    m = g.to_occupancy_map(occ_thresh=0.2)      # hits / visits = 1 / 4 > 0.2
    assert m.data[0, 5] == 100 and m.data[0, 0] == 0 and m.data[5, 5] == -1
    assert g.to_occupancy_map(occ_thresh=0.3).data[0, 5] == 0


def test_nan_endpoints_are_skipped_and_sizes_checked():
    g = LogOddsGrid(0.1, (0, 0, 1, 1))
    assert g.integrate((0.5, 0.5), np.array([[np.nan, 0.2]]), np.array([True])) is None
    with pytest.raises(ValueError):
        g.integrate((0.5, 0.5), np.zeros((3, 2)), np.zeros(2, bool))
    with pytest.raises(ValueError):
        LogOddsGrid(0.0)
