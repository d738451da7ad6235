"""Evidence per hypothesis while the filter is lost (ours, issue #3): which compact cluster the scans favour.

While lost, the particle filter weighs with a tempered likelihood (particle_filter.py), so that rival
modes survive until the drive separates them. A mode's particle mass then follows the *average* tempered
fit of its particles, which depends on how the roughening spreads them around the mode's peak more than on
the peak itself: on the course track the left corridor heading north (the 180 deg rotation of the right
corridor about (0, 2.0)) gained mass from 35 % to 72 % over 1.5 m while the true mode's best particle fitted
the scans better on every update (untempered 60-beam log-likelihood ratio of the two rigid trajectories:
21 at 2 m, 48 at 5 m of travel).

This tracker keeps, per compact cluster (a hypothesis), the sum of its *peak* log-likelihood over the
updates: the best fit (sum over the beams of log pz) among `sample` particles drawn from the cluster (a fixed
number, so that a cluster with more particles does not get a higher maximum by chance), scaled by
min(MAX_GAIN, the update's travel / `step`) (a standing car adds nothing; the real node, busy while lost,
updates every 0.1-0.3 m; the first scan counts once). A cluster inherits the score of the nearest hypothesis
whose pose, moved by the odometry increment, lies within `match_xy` / `match_a` of its mean. A hypothesis
whose cluster is gone (its particles dropped by the margin, or died out in resampling) is remembered, moved
with the odometry, with its gap to the best but never ahead of it (it is not judged while it has no
particles, so it is assumed to keep pace with the best): a cluster that forms there again (injected poses)
inherits that score, so a rival the scans had ruled out does not come back level, and the true place, if
its particles died out while it led, comes back level with the best, and ahead as the scans go on.
A cluster where nothing was scored starts level with the best (clusters become compact at different
times, and the evidence before that says nothing about them; from then on the scans separate them).
Scores are relative to the best one (the best has 0).

Units: poses (x [m], y [m], yaw [rad]) in the map frame; scores in nats.
"""
from typing import List, NamedTuple

import numpy as np

from project4.geometry import compose, relative, wrap_angle
from project4.localization.clustering import cluster_labels, cluster_stats

MAX_GAIN = 2.0   # one scan's peak fit counts at most this many `step`s of travel
HYPOTHESIS_TIE = 2.0   # [nats] peak-fit scores this close are a tie (the estimate takes the heavier cluster)
HYPOTHESIS_STEP = 0.05  # [m] travel per unit of evidence when the filter has no global_tempering_step
MAX_REMEMBERED = 200    # hypotheses without a cluster that are remembered


class Hypothesis(NamedTuple):
    """pose (3,) cluster mean; score [nats] relative to the best (0 = best); weight: particle mass;
    label: the cluster's label in the last update's labelling (HypothesisTracker.labels). A remembered one
    (its cluster gone) has weight 0 and label -1."""
    pose: np.ndarray
    score: float
    weight: float
    label: int


class HypothesisTracker:
    """Peak-likelihood scores of the filter's compact clusters (see the module doc).

    max_std_xy [m], max_std_a [rad]: a cluster is a hypothesis only when this compact; min_weight: and
    carries at least this share of the weight; sample: particles per cluster whose best fit is its peak.
    """

    def __init__(self, max_std_xy=1.0, max_std_a=0.3, min_weight=0.002, sample=1000, match_xy=1.0, match_a=0.5,
                 step=0.05):
        for name, value in (('max_std_xy', max_std_xy), ('max_std_a', max_std_a), ('sample', sample),
                            ('match_xy', match_xy), ('match_a', match_a)):
            if not value > 0:
                raise ValueError(f'{name} must be > 0, got {value!r}')
        self.max_std_xy = float(max_std_xy)
        self.max_std_a = float(max_std_a)
        self.min_weight = float(min_weight)
        self.sample = int(sample)
        self.match_xy = float(match_xy)
        self.match_a = float(match_a)
        self.step = float(step)
        self.reset()

    def reset(self):
        self.hypotheses: List[Hypothesis] = []
        self.remembered: List[Hypothesis] = []   # hypotheses whose cluster is gone (label -1)
        self.labels = None

    def update(self, particles, weights, total_fit, odom_old, odom_new, travel, rng):
        """Score the clusters of particles (N, 3) / weights (N,) with total_fit (N,) (sum over the beams of
        log pz of this scan; -inf off free space). odom_old, odom_new (3,): odometry poses of the previous and
        this update (None: no motion); travel [m]: odometry distance of this update. Returns the hypotheses,
        best score first; self.labels (N,) the cluster label of each particle."""
        labels, n = cluster_labels(particles)
        self.labels = labels
        delta = None
        if odom_old is not None and odom_new is not None:
            delta = relative(np.asarray(odom_old, float), np.asarray(odom_new, float))
        prev = self.hypotheses + self.remembered          # live ones first, then the remembered
        poses = np.array([h.pose for h in prev], dtype=float).reshape(-1, 3)
        moved = poses if (delta is None or not prev) else compose(poses, delta)
        if n == 0:
            self._remember(prev, moved, set(), 0.0)
            self.hypotheses = []
            return self.hypotheses
        stats = cluster_stats(particles, weights, labels, n)
        # evidence per `step` of travel (a slow or standing car repeats the same view), but one scan counts
        # at most MAX_GAIN times: after a slow update (the first one after global_localization weighs 50000
        # poses: the real node's next update covered 0.8 m) one scan counted 16 times took the true
        # cluster, misplaced by the long noise-free step, 20 nats down
        gain = 1.0 if (odom_old is None or self.step <= 0) else min(MAX_GAIN, max(float(travel), 0.0) / self.step)
        order = np.argsort(labels, kind='stable')
        bounds = np.searchsorted(labels[order], np.arange(n + 1))
        level = max((h.score for h in self.hypotheses), default=0.0)
        matched = set()
        inherited = []   # per cluster in out: the score it inherited (before this update's fit)
        out = []
        for c, st in enumerate(stats):
            cov = st.cov
            if (st.weight < self.min_weight or np.sqrt(max(cov[0, 0] + cov[1, 1], 0.0)) > self.max_std_xy
                    or np.sqrt(max(cov[2, 2], 0.0)) > self.max_std_a):
                continue
            members = order[bounds[c]:bounds[c + 1]]
            if members.size > self.sample:
                members = rng.choice(members, self.sample, replace=False)
            fits = total_fit[members]
            peak = float(np.max(np.where(np.isnan(fits), -np.inf, fits)))
            if not np.isfinite(peak):
                continue
            score = level
            if prev:
                d = np.hypot(moved[:, 0] - st.mean[0], moved[:, 1] - st.mean[1])
                d[(d > self.match_xy) | (np.abs(wrap_angle(moved[:, 2] - st.mean[2])) > self.match_a)] = np.inf
                near = np.flatnonzero(np.isfinite(d))
                matched.update(near.tolist())          # a place that is alive is not remembered
                if near.size:
                    score = prev[int(np.argmin(d))].score
            inherited.append(score)
            out.append(Hypothesis(st.mean, score + gain * peak, st.weight, c))
        shift = 0.0
        if out:
            k_top = int(np.argmax([h.score for h in out]))
            top = out[k_top].score
            shift = -inherited[k_top]   # the new best's old score: the remembered keep their gap to it
            out = sorted((h._replace(score=h.score - top) for h in out), key=lambda h: -h.score)
        self._remember(prev, moved, matched, shift)
        self.hypotheses = out
        return out

    def _remember(self, prev, moved, matched, shift):
        """Remember the hypotheses of prev (moved (K, 3): their poses moved by the odometry) that no cluster
        matched. A remembered one is assumed to keep pace with the best: its score keeps its gap to the new
        best's score before this update (+ shift), but is never above the best (0): unobserved, a lead is not
        kept (a kept lead would revive a stale place). The
        MAX_REMEMBERED with the largest |score| are kept (one at 0 tells little: a new cluster starts level
        with the best anyway)."""
        gone = [Hypothesis(q, min(h.score + shift, 0.0), 0.0, -1) for k, (h, q) in enumerate(zip(prev, moved))
                if k not in matched]
        gone.sort(key=lambda h: -abs(h.score))
        self.remembered = gone[:MAX_REMEMBERED]

