"""Peak-likelihood scores of the lost filter's compact clusters (project4.localization.hypotheses)."""
import numpy as np

from project4.geometry import compose
from project4.localization.hypotheses import HypothesisTracker
from project4.testing import seeded_rng

A = np.array([1.0, 2.0, 0.3])
B = np.array([6.0, -1.0, -2.0])


def _cloud(rng, centre, n, std=(0.05, 0.05, 0.02)):
    return centre + rng.normal(0.0, std, (n, 3))


def _fits(particles, a, peaks, rng):
    """Total fit per particle: its cluster's peak (the one at a: peaks[0], the other: peaks[1]) minus a random
    shortfall, the best particle of each cluster exactly at the peak."""
    near_a = np.hypot(*(particles[:, :2] - a[:2]).T) < 1.0
    f = np.where(near_a, peaks[0], peaks[1]) - rng.exponential(2.0, len(particles))
    f[np.argmax(np.where(near_a, f, -np.inf))] = peaks[0]
    f[np.argmax(np.where(~near_a, f, -np.inf))] = peaks[1]
    return f


def test_scores_sum_the_peak_differences_along_the_odometry():
    rng = seeded_rng(0)
    tracker = HypothesisTracker(sample=100000, step=0.05)
    a = A.copy()
    p = np.vstack([_cloud(rng, a, 300), _cloud(rng, B, 900)])   # B has 3x the particles
    w = np.full(len(p), 1.0 / len(p))
    odom = np.array([0.0, 0.0, 0.0])
    delta = np.array([0.05, 0.0, 0.01])
    for k in range(5):
        new = compose(odom, delta)
        p = compose(p, delta)                        # the clusters move with the odometry
        a = compose(a, delta)
        hyp = tracker.update(p, w, _fits(p, a, (-30.0, -32.5), rng), odom if k else None, new, 0.05, rng)
        odom = new
    assert len(hyp) == 2
    assert np.hypot(*(hyp[0].pose[:2] - a[:2])) < 0.1          # A is best although B is heavier
    assert hyp[0].score == 0.0 and abs(hyp[1].score + 5 * 2.5) < 1e-9
    assert hyp[1].weight > 2 * hyp[0].weight
    # an update covering twice the travel counts twice (at most MAX_GAIN = 2); half the travel counts half
    new = compose(odom, delta)
    p = compose(p, delta)
    a = compose(a, delta)
    hyp = tracker.update(p, w, _fits(p, a, (-30.0, -32.5), rng), odom, new, 0.10, rng)
    assert abs(hyp[1].score + 7 * 2.5) < 1e-9
    hyp = tracker.update(p, w, _fits(p, a, (-30.0, -32.5), rng), new, new, 0.025, rng)
    assert abs(hyp[1].score + 7.5 * 2.5) < 1e-9
    hyp = tracker.update(p, w, _fits(p, a, (-30.0, -32.5), rng), new, new, 0.5, rng)
    assert abs(hyp[1].score + 9.5 * 2.5) < 1e-9


def test_new_cluster_starts_level_with_the_best_and_diffuse_clouds_are_not_hypotheses():
    rng = seeded_rng(1)
    tracker = HypothesisTracker(sample=100000)
    a = np.array([1.0, 2.0, 0.3])
    p = _cloud(rng, a, 500)
    w = np.full(len(p), 1.0 / len(p))
    tracker.update(p, w, np.full(len(p), -10.0), None, None, 0.05, rng)
    tracker.update(p, w, np.full(len(p), -10.0), np.zeros(3), np.zeros(3), 0.05, rng)
    # a second compact cluster appears, plus a dense diffuse cloud (3 m x 3 m, every yaw) that is no hypothesis
    b = np.array([6.0, -1.0, -2.0])
    diffuse = rng.uniform([-1.5, -9.5, -np.pi], [1.5, -6.5, np.pi], (8000, 3))
    q = np.vstack([p, _cloud(rng, b, 500), diffuse])
    w = np.full(len(q), 1.0 / len(q))
    fit = np.concatenate([np.full(500, -10.0), np.full(500, -9.0), np.full(8000, -1.0)])
    hyp = tracker.update(q, w, fit, np.zeros(3), np.zeros(3), 0.05, rng)
    assert len(hyp) == 2                               # the diffuse cloud is not scored
    assert np.hypot(*(hyp[0].pose[:2] - b[:2])) < 0.1 and abs(hyp[1].score + 1.0) < 1e-9
    assert tracker.labels.shape == (9000,)



def test_margin_inside_the_tie_is_refused_and_nan_fits_do_not_hide_a_cluster():
    import pytest
    from project4.localization.config import AmclConfig
    with pytest.raises(ValueError, match='global_hypothesis_margin'):
        AmclConfig(global_hypothesis_margin=1.0).validate()
    AmclConfig(global_hypothesis_margin=20.0).validate()
    rng = seeded_rng(0)
    particles = np.concatenate([rng.normal([0, 0, 0], [0.05, 0.05, 0.02], (300, 3)),
                                rng.normal([5, 0, 1], [0.05, 0.05, 0.02], (300, 3))])
    fit = np.full(600, -10.0)
    fit[:5] = np.nan                                      # a few bad beams' sums: the cluster still counts
    hyp = HypothesisTracker().update(particles, np.full(600, 1 / 600), fit, None, None, 0.0, rng)
    assert len(hyp) == 2


def test_a_cluster_that_forms_where_a_hypothesis_died_inherits_its_score():
    # A leads B by 10 nats and c (alive throughout) by 4; then A and B die out and the odometry moves on 1.5 m
    # (more than match_xy); clusters form again at A and B (injected poses): B's 6 behind c, not level with
    # the best; A's level with c (a lead is not kept unobserved), and ahead once it fits better
    rng = seeded_rng(2)
    tracker = HypothesisTracker(sample=100000, step=0.05)
    c = np.array([-5.0, 4.0, 1.0])
    p = np.vstack([_cloud(rng, A, 300), _cloud(rng, B, 300), _cloud(rng, c, 300)])
    fit = np.concatenate([np.full(300, -30.0), np.full(300, -40.0), np.full(300, -34.0)])
    odom = np.zeros(3)
    tracker.update(p, np.full(900, 1 / 900), fit, None, odom, 0.0, rng)
    step = np.array([1.5, 0.0, 0.0])
    a, b, c = compose(A, step), compose(B, step), compose(c, step)
    q = _cloud(rng, c, 300)
    hyp = tracker.update(q, np.full(300, 1 / 300), np.full(300, -30.0), odom, step, 0.05, rng)
    assert len(hyp) == 1 and hyp[0].score == 0.0
    assert sorted(round(h.score, 9) for h in tracker.remembered) == [-6.0, 0.0]
    for h in tracker.remembered:
        assert min(np.abs(h.pose - a).max(), np.abs(h.pose - b).max()) < 0.02   # moved with the odometry
    r = np.vstack([_cloud(rng, a, 300), _cloud(rng, b, 300), _cloud(rng, c, 300)])
    fit = np.concatenate([np.full(300, -29.0), np.full(300, -30.0), np.full(300, -30.0)])
    hyp = tracker.update(r, np.full(900, 1 / 900), fit, step, step, 0.05, rng)
    assert len(hyp) == 3
    places = (a, b, c)
    by_place = {min(range(3), key=lambda k: np.hypot(*(h.pose[:2] - places[k][:2]))): h.score for h in hyp}
    assert sorted(by_place) == [0, 1, 2]
    assert by_place[0] == 0.0 and abs(by_place[2] + 1.0) < 1e-9 and abs(by_place[1] + 7.0) < 1e-9
    assert not tracker.remembered
