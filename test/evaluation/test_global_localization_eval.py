"""Issue #19's two targets: the claimed std of a covariance, the confident-and-wrong count, place by place."""
import numpy as np
import pytest

from project4.evaluation.global_localization import claimed_std, confident_wrong, places, run_meets, share_met


def test_claimed_std_is_the_widest_direction():
    # two mirror hypotheses 10 m apart along x: std 5 m along x, tight along y: that claims nothing
    cov = np.diag([25.0, 0.01, 0.1])
    assert claimed_std(cov) == pytest.approx(5.0)
    rot = np.array([[np.cos(0.7), -np.sin(0.7)], [np.sin(0.7), np.cos(0.7)]])
    cov[:2, :2] = rot @ np.diag([0.04, 0.0001]) @ rot.T
    assert claimed_std(cov) == pytest.approx(0.2)
    assert np.isnan(claimed_std(np.full((3, 3), np.nan)))


def test_confident_wrong_counts_only_published_confident_far_poses():
    err = np.array([2.0, 2.0, 0.1, 2.0, 0.9])
    std = np.array([0.1, 0.6, 0.1, np.nan, 0.1])   # confident+wrong, unsure, right, not published, near
    assert confident_wrong(err, std) == 1
    with pytest.raises(ValueError, match='shape'):
        confident_wrong(err, std[:3])


def test_places_judge_each_run_against_its_place():
    told = {0.0: 0.5, 5.0: None, 9.01: 3.0}
    runs = [dict(place=0, start_m=0.0, converged_after_m=1.9), dict(place=0, start_m=0.0, converged_after_m=2.1),
            dict(place=1, start_m=5.0, converged_after_m=None), dict(place=2, start_m=9.0, converged_after_m=None)]
    rows = places(told, runs)
    assert [r.place for r in rows] == [0, 1, 2]
    assert rows[0].met == [True, False]          # d* 0.5 + 1.5 m allows 2.0 m
    assert rows[1].met == [None]                 # never told apart: not judged
    assert rows[2].met == [False]                # never converged
    assert share_met(rows) == (1, 3)
    assert run_meets(4.4, 3.0) and not run_meets(4.6, 3.0)
    with pytest.raises(ValueError, match='without a d'):
        places({0.0: 1.0}, [dict(place=3, start_m=2.0, converged_after_m=1.0)])
