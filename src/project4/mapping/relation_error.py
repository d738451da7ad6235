"""The relation metric of the Freiburg SLAM benchmark: a trajectory scored on reference relative motions.

R. Kuemmerle, B. Steder, C. Dornhege, M. Ruhnke, G. Grisetti, C. Stachniss, A. Kleiner, "On measuring the
accuracy of SLAM algorithms", Autonomous Robots 27(4), 2009, section 4: a relation (t1, t2, delta) is the true
motion delta of the robot from its pose at time t1 to its pose at time t2, in the frame of the t1 pose. For the
estimated poses x1, x2 at those times the estimated motion is e = x1^-1 (+) x2, and its error is
epsilon = e (-) delta (= delta^-1 (+) e). The metric is the mean (and standard deviation) over all relations of
the translational error |(epsilon_x, epsilon_y)| [m] and, separately, of the absolute rotational error
|epsilon_theta| [deg]; the benchmark's own evaluator also prints the squared variants [m^2], [deg^2].
(|epsilon_xy| equals the distance between the two motions' translations, whichever way the difference is
taken, and |epsilon_theta| the wrapped difference of their rotations.)

Pose at a relation stamp t (the paper's procedure for trajectories that do not hold a pose at every scan):
the trajectory's pose nearest in time, if it is within max_dt (0.1 s); otherwise that nearest pose moved by
the odometry between its stamp and t, x(t) = x_n (+) (o(t_n)^-1 (+) o(t)), the odometry o linearly
interpolated in time (heading along the shortest arc; odometry='nearest' takes the odometry sample nearest in
time instead, which on the corrected Freiburg logs with their 10 Hz /odom gives intel 0.067 m where the
interpolated odometry gives 0.069, aces 0.058 where it gives 0.043). A relation is dropped (and counted) when
a stamp lies outside the trajectory's time span (by more than max_dt), or needs the odometry where there is
none.

Relations files (the benchmark's `.relations`): one relation per line, `t1 t2 x y z roll pitch yaw`
(z, roll and pitch are 0 for these planar logs); '#' starts a comment.
"""
from dataclasses import dataclass

import numpy as np

from project4.datasets.errors import DatasetError
from project4.geometry import compose, relative, wrap_angle

MAX_DT = 0.1   # [s] a trajectory pose this close in time to a relation stamp is taken as the pose at that stamp
ODOMETRY_LOOKUPS = ('linear', 'nearest')   # how the odometry is read between its samples


@dataclass(frozen=True, eq=False)
class Relations:
    """M reference relations: stamps t1, t2 (M,) [s] and motion (M, 3) (x [m], y [m], yaw [rad]) from the
    t1 pose to the t2 pose, in the frame of the t1 pose."""
    t1: np.ndarray
    t2: np.ndarray
    motion: np.ndarray
    name: str = ''

    def __post_init__(self):
        t1 = np.asarray(self.t1, dtype=np.float64).reshape(-1)
        t2 = np.asarray(self.t2, dtype=np.float64).reshape(-1)
        motion = np.asarray(self.motion, dtype=np.float64)
        if t2.shape != t1.shape or motion.shape != (t1.size, 3):
            raise ValueError(f'{self.name}: need t1 (M,), t2 (M,), motion (M, 3); got {t1.shape}, {t2.shape}, '
                             f'{motion.shape}')
        if not (np.isfinite(t1).all() and np.isfinite(t2).all() and np.isfinite(motion).all()):
            raise ValueError(f'{self.name}: relation stamps and motions must be finite')
        for name, value in (('t1', t1), ('t2', t2), ('motion', motion)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    def __len__(self):
        return self.t1.size


def load_relations(path):
    """Read a benchmark relations file (`t1 t2 x y z roll pitch yaw` per line) -> Relations.

    Raises DatasetError naming the file and line for a line without 8 numbers, a non-finite value, or no
    relation at all.
    """
    rows = []
    try:
        with open(path, 'r') as f:
            for lineno, line in enumerate(f, 1):
                text = line.split('#', 1)[0].strip()
                if not text:
                    continue
                tok = text.split()
                try:
                    row = [float(v) for v in tok]
                except ValueError:
                    raise DatasetError(f'{path}:{lineno}: not a number in {text!r}') from None
                if len(row) != 8:
                    raise DatasetError(f'{path}:{lineno}: need 8 numbers (t1 t2 x y z roll pitch yaw), got {len(row)}')
                if not np.isfinite(row).all():
                    raise DatasetError(f'{path}:{lineno}: non-finite value in {text!r}')
                rows.append(row)
    except (OSError, UnicodeDecodeError) as e:
        raise DatasetError(f'{path}: cannot read: {e}') from None
    if not rows:
        raise DatasetError(f'{path}: no relations')
    a = np.array(rows)
    return Relations(a[:, 0], a[:, 1], a[:, [2, 3, 7]], str(path))


def _timed_poses(times, poses, what):
    times = np.asarray(times, dtype=np.float64).reshape(-1)
    poses = np.asarray(poses, dtype=np.float64)
    if poses.shape != (times.size, 3) or times.size == 0:
        raise ValueError(f'{what}: need times (T,) and poses (T, 3) with T >= 1, got {times.shape}, {poses.shape}')
    if not (np.isfinite(times).all() and np.isfinite(poses).all()):
        raise ValueError(f'{what}: times and poses must be finite')
    if np.any(np.diff(times) < 0):     # a logger's stamps may go back a little: order by time
        order = np.argsort(times, kind='stable')
        times, poses = times[order], poses[order]
    return times, poses


def _nearest(times, query):
    """Index (Q,) of the time nearest each query in increasing times (T,)."""
    k = np.minimum(np.clip(np.searchsorted(times, query), 1, max(times.size - 1, 1)), times.size - 1)
    prev = np.maximum(k - 1, 0)
    return np.where(np.abs(times[prev] - query) <= np.abs(times[k] - query), prev, k)


def _interpolate(times, poses, query, lookup='linear'):
    """Poses (T, 3) at increasing times, linearly interpolated at query (Q,) (heading along the shortest arc),
    or (lookup 'nearest') the pose nearest in time."""
    if lookup == 'nearest':
        return poses[_nearest(times, query)]
    theta = np.unwrap(poses[:, 2])
    return np.column_stack([np.interp(query, times, poses[:, 0]), np.interp(query, times, poses[:, 1]),
                            wrap_angle(np.interp(query, times, theta))])


def poses_at(times, poses, query, odom_times=None, odom_poses=None, max_dt=MAX_DT, odometry='linear'):
    """The trajectory's pose at each query stamp, as the benchmark defines it (see the module docstring).

    times (T,) [s] (taken in time order), poses (T, 3) the trajectory (base frame in the map frame); query (Q,) [s];
    odom_times (S,), odom_poses (S, 3) the odometry (base frame in the odom frame) or None, read between its
    samples as `odometry` says ('linear' or 'nearest', see the module docstring).
    Returns (poses (Q, 3), found (Q,) bool, by_odometry (Q,) bool): found is False where the stamp is outside
    the trajectory's span by more than max_dt, or needs the odometry outside its span (or none is given).
    """
    times, poses = _timed_poses(times, poses, 'trajectory')
    query = np.asarray(query, dtype=np.float64).reshape(-1)
    if not max_dt >= 0:
        raise ValueError(f'max_dt must be >= 0 [s], got {max_dt!r}')
    if odometry not in ODOMETRY_LOOKUPS:
        raise ValueError(f'odometry must be one of {ODOMETRY_LOOKUPS}, got {odometry!r}')
    n = _nearest(times, query)
    gap = np.abs(times[n] - query)
    out = poses[n].copy()
    inside = (query >= times[0] - max_dt) & (query <= times[-1] + max_dt)
    by_odom = inside & (gap > max_dt)
    found = inside & ~by_odom
    if odom_times is not None and by_odom.any():
        ot, op = _timed_poses(odom_times, odom_poses, 'odometry')
        q, tn = query[by_odom], times[n[by_odom]]
        covered = (np.minimum(q, tn) >= ot[0]) & (np.maximum(q, tn) <= ot[-1])
        step = relative(_interpolate(ot, op, tn, odometry), _interpolate(ot, op, q, odometry))
        moved = compose(poses[n[by_odom]], step)
        idx = np.flatnonzero(by_odom)
        out[idx[covered]] = moved[covered]
        found[idx[covered]] = True
        by_odom[idx[~covered]] = False
    else:
        by_odom[:] = False
    return out, found, by_odom


@dataclass(frozen=True, eq=False)
class RelationError:
    """The relation metric's summary (Kuemmerle et al. 2009); std is the population standard deviation.

    relations: how many relations were scored; dropped: how many were not (a stamp outside the trajectory, or
    needing odometry that does not cover it); by_odometry: relation endpoints placed by the odometry (nearest
    pose more than max_dt away). trans_*: |(ex, ey)| [m]; rot_*: |e_theta| [deg]; trans2_* [m^2] and
    rot2_* [deg^2]: their squares, as the benchmark's evaluator prints. trans_errors, rot_errors (M,): per
    scored relation [m], [deg]; used (len(relations),) bool: which relations were scored.
    """
    relations: int
    dropped: int
    by_odometry: int
    trans_mean: float
    trans_std: float
    rot_mean: float
    rot_std: float
    trans2_mean: float
    trans2_std: float
    rot2_mean: float
    rot2_std: float
    trans_errors: np.ndarray
    rot_errors: np.ndarray
    used: np.ndarray

    def summary(self):
        """The scalar figures as a dict (for JSON reports)."""
        return {name: getattr(self, name) for name in ('relations', 'dropped', 'by_odometry', 'trans_mean',
                                                        'trans_std', 'rot_mean', 'rot_std', 'trans2_mean',
                                                        'trans2_std', 'rot2_mean', 'rot2_std')}


def _mean_std(e):
    return (float(e.mean()), float(e.std())) if e.size else (float('nan'), float('nan'))


def relation_error(relations, times, poses, odom_times=None, odom_poses=None, max_dt=MAX_DT, odometry='linear'):
    """Score a trajectory (times (T,) [s], poses (T, 3)) on `relations` (Relations) -> RelationError.

    odom_times (S,), odom_poses (S, 3): the odometry used where no trajectory pose is within max_dt [s] of a
    relation stamp (None: such relations are dropped), read between its samples as `odometry` says.
    """
    q = np.concatenate([relations.t1, relations.t2])
    at, found, by_odom = poses_at(times, poses, q, odom_times, odom_poses, max_dt, odometry)
    m = len(relations)
    used = found[:m] & found[m:]
    est = relative(at[:m][used], at[m:][used])
    err = relative(relations.motion[used], est)
    trans = np.hypot(err[:, 0], err[:, 1])
    rot = np.degrees(np.abs(wrap_angle(err[:, 2])))
    tm, ts = _mean_std(trans)
    rm, rs = _mean_std(rot)
    t2m, t2s = _mean_std(trans ** 2)
    r2m, r2s = _mean_std(rot ** 2)
    n_odom = int(np.count_nonzero(by_odom[:m] & used) + np.count_nonzero(by_odom[m:] & used))
    for a in (trans, rot, used):
        a.setflags(write=False)
    return RelationError(int(used.sum()), int(m - used.sum()), n_odom, tm, ts, rm, rs, t2m, t2s, r2m, r2s,
                         trans, rot, used)
