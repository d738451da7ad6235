"""Random circuit tracks: closed-loop corridors of varying width and curvature, with wall bumps and boxes.

Construction (all lengths in metres, in the map frame):
1. Centre line: a periodic cubic spline through K control points at jittered angles and radii around the
   origin, stretched by a random aspect ratio. Candidates are kept only if the radius of curvature stays
   at or above `min_turn_radius`, the loop has both a sharp turn (radius below `sharp_turn_radius`) and a
   gentle stretch (above `gentle_turn_radius`), and distant parts of the loop stay apart by both
   corridors plus both walls plus `wall_gap`.
2. Half-width profile h(s): a random periodic Fourier series along the arc length s, scaled so that the
   width 2h runs from exactly `min_width` to `max_width`.
3. Raster: a cell is free when its centre lies within h of the nearest centre-line sample, wall within
   h + `wall_thickness`; the region enclosed by the loop is occupied, the region outside unknown.
4. Obstacles: `n_bumps` rectangles jutting from a wall and `n_boxes` free-standing boxes, placed only where
   the corridor is wide enough that the centre line keeps `min_width` / 2 of clearance (checked exactly
   against every centre-line sample, so the narrowest passage along the line stays >= min_width);
   `n_narrow_bumps` bumps leave exactly `narrow_gap` beside them (short of the centre line).
The hard cases (off by default, so that a seed gives the same track as before): `n_hairpins` control points
become fingers ending in a half circle of radius `hairpin_radius` (the corridor there narrowed so the legs
stay apart), `n_chicanes` become sideways steps; `width_harmonics` > 4 changes the width more often.
5. Start pose: on the centre line where it is nearly straight, facing along the driving direction
   (clockwise or counterclockwise, drawn at random unless configured).
Everything is drawn from one `np.random.Generator`, so a seed reproduces a track.
"""
from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from scipy import interpolate, ndimage, spatial

from project4.maps.drawing import Rect, paint, rectangle_mask
from project4.maps.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap
from project4.maps.track_io import save_track

DIRECTIONS = ('clockwise', 'counterclockwise')


@dataclass(frozen=True)
class TrackConfig:
    """Parameters of a random track (lengths [m], angles [rad])."""
    resolution: float = 0.05  # [m/cell]
    min_width: float = 1.0  # narrowest free corridor (and narrowest passage along the centre line) [m]
    max_width: float = 2.6  # widest free corridor [m]
    wall_thickness: float = 0.2  # [m]
    wall_gap: float = 0.4  # least distance between the walls of two distant parts of the loop [m]
    mean_radius: float = 7.5  # mean distance of the control points from the track centre [m]
    radius_jitter: float = 0.4  # relative spread of the control points' radii
    aspect_range: tuple = (0.6, 1.0)  # the loop is squeezed along one random axis by a factor in this range
    n_control: int = 10  # control points of the centre-line spline
    min_turn_radius: float = 1.6  # least radius of curvature of the centre line [m]
    sharp_turn_radius: float = 3.0  # the loop must have a turn tighter than this [m]
    gentle_turn_radius: float = 10.0  # ... and a stretch straighter than this [m]
    n_bumps: int = 4  # rectangles jutting out of the walls
    bump_depth: tuple = (0.25, 0.6)  # how far a bump reaches into the corridor [m]
    bump_length: tuple = (0.4, 1.5)  # bump size along the corridor [m]
    n_boxes: int = 2  # free-standing boxes
    box_size: tuple = (0.3, 0.7)  # box side lengths drawn from this range [m]
    box_gap: float = 0.3  # least free gap between a box and the wall behind it [m]
    border: float = 0.5  # unknown margin around the outer wall [m]
    direction: Optional[str] = None  # 'clockwise', 'counterclockwise' or None (random)
    max_attempts: int = 200  # centre-line candidates tried before giving up
    # the hard cases (all off by default: the same seed then gives the same track as without them)
    n_hairpins: int = 0  # fingers of the loop ending in a half circle (a hairpin), in or out at random
    hairpin_radius: tuple = (1.1, 1.5)  # centre-line radius of a hairpin [m] (min_turn_radius must allow it)
    hairpin_depth: tuple = (2.5, 4.0)  # length of a hairpin's straight legs [m]
    n_chicanes: int = 0  # S-bends: the centre line steps sideways by chicane_offset within chicane_length
    chicane_offset: tuple = (0.8, 1.5)  # [m]
    chicane_length: tuple = (3.0, 5.0)  # [m]
    n_narrow_bumps: int = 0  # bumps leaving exactly narrow_gap of free width (they may pass min_width)
    narrow_gap: float = 0.85  # [m]
    width_harmonics: int = 4  # Fourier terms of the width profile (more: the width changes more often)

    def validate(self):
        positive = ('resolution', 'min_width', 'max_width', 'wall_thickness', 'mean_radius', 'min_turn_radius',
                    'sharp_turn_radius', 'gentle_turn_radius')
        for name in positive:
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f'parameter {name} must be a positive number, got {value!r}')
        if self.max_width < self.min_width:
            raise ValueError(f'parameter max_width ({self.max_width}) must be >= min_width ({self.min_width})')
        if self.min_width < 4 * self.resolution:
            raise ValueError(f'parameter min_width ({self.min_width}) must span at least 4 cells '
                             f'of {self.resolution} m')
        if not self.min_turn_radius < self.sharp_turn_radius < self.gentle_turn_radius:
            raise ValueError('parameters must satisfy min_turn_radius < sharp_turn_radius < gentle_turn_radius, got '
                             f'{self.min_turn_radius}, {self.sharp_turn_radius}, {self.gentle_turn_radius}')
        if not 0 <= self.radius_jitter < 1:
            raise ValueError(f'parameter radius_jitter must lie in [0, 1), got {self.radius_jitter!r}')
        if self.n_control < 4:
            raise ValueError(f'parameter n_control must be >= 4, got {self.n_control!r}')
        for name in ('aspect_range', 'bump_depth', 'bump_length', 'box_size'):
            lo, hi = getattr(self, name)
            if not 0 < lo <= hi:
                raise ValueError(f'parameter {name} must be a range (lo, hi) with 0 < lo <= hi, '
                                 f'got {getattr(self, name)!r}')
        for name in ('hairpin_radius', 'hairpin_depth', 'chicane_offset', 'chicane_length'):
            lo, hi = getattr(self, name)
            if not 0 < lo <= hi:
                raise ValueError(f'parameter {name} must be a range (lo, hi) with 0 < lo <= hi, '
                                 f'got {getattr(self, name)!r}')
        if self.n_hairpins and self.hairpin_radius[0] < self.min_turn_radius:
            raise ValueError(f'parameter min_turn_radius ({self.min_turn_radius}) must allow the hairpins\' '
                             f'radius {self.hairpin_radius[0]}')
        if not (np.isfinite(self.narrow_gap) and self.narrow_gap >= 4 * self.resolution):
            raise ValueError(f'parameter narrow_gap must span at least 4 cells, got {self.narrow_gap!r}')
        if self.width_harmonics < 1:
            raise ValueError(f'parameter width_harmonics must be >= 1, got {self.width_harmonics!r}')
        for name in ('n_bumps', 'n_boxes', 'max_attempts', 'n_hairpins', 'n_chicanes', 'n_narrow_bumps'):
            if getattr(self, name) < 0:
                raise ValueError(f'parameter {name} must be >= 0, got {getattr(self, name)!r}')
        for name in ('wall_gap', 'box_gap', 'border'):
            if not getattr(self, name) >= 0:
                raise ValueError(f'parameter {name} must be >= 0, got {getattr(self, name)!r}')
        if self.direction is not None and self.direction not in DIRECTIONS:
            raise ValueError(f'parameter direction must be one of {", ".join(DIRECTIONS)} or None, '
                             f'got {self.direction!r}')


@dataclass(frozen=True, eq=False)
class Track:
    """A generated track.

    occupancy_map: the map (free corridor, walls, occupied inside, unknown outside).
    start_pose: (3,) (x, y, yaw) on the centre line facing the driving direction.
    centerline: (N, 2) centre line in driving order starting at the start pose, ~resolution/2 apart.
    half_width: (N,) half of the corridor width at each centre-line point before obstacles [m].
    curvature: (N,) signed curvature of the centre line [1/m] (positive turning left).
    direction: 'clockwise' or 'counterclockwise'.
    obstacles: the bump and box rectangles, (kind, Rect) pairs (kind 'bump', 'box' or 'narrow').
    """
    occupancy_map: OccupancyMap
    start_pose: np.ndarray
    centerline: np.ndarray
    half_width: np.ndarray
    curvature: np.ndarray
    direction: str
    obstacles: list = field(default_factory=list)

    @property
    def length(self):
        """Length of the closed centre line [m]."""
        closed = np.vstack([self.centerline, self.centerline[:1]])
        return float(np.linalg.norm(np.diff(closed, axis=0), axis=1).sum())

    def save(self, basename):
        """Write basename.yaml + basename.pgm (map_server format with start_pose and direction); returns the YAML."""
        return save_track(self.occupancy_map, str(basename) + '.yaml', str(basename) + '.pgm',
                          extra={'start_pose': list(self.start_pose), 'direction': self.direction})


class TrackGenerationError(RuntimeError):
    """No acceptable track was found within max_attempts."""


def _arc_lengths(points):
    """Cumulative arc length (N + 1,) of a closed polyline (N, 2), the last entry being the loop length."""
    closed = np.vstack([points, points[:1]])
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(closed, axis=0), axis=1))])


def _candidate_centerline(config, rng, spacing):
    """One random closed spline: points (N, 2) evenly spaced, and signed curvature (N,)."""
    k = config.n_control
    angles = 2 * np.pi * (np.arange(k) + rng.uniform(-0.3, 0.3, k)) / k
    radii = config.mean_radius * (1 + config.radius_jitter * rng.uniform(-1, 1, k))
    pts = np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1)
    squeeze = rng.uniform(*config.aspect_range)
    axis = rng.uniform(0, np.pi)
    c, s = np.cos(axis), np.sin(axis)
    rot = np.array([[c, -s], [s, c]])
    pts = (pts @ rot) * (1.0, squeeze) @ rot.T
    fingers = []
    if config.n_hairpins or config.n_chicanes:
        pts, fingers = _insert_features(config, rng, pts)
    closed = np.vstack([pts, pts[:1]])
    t = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(closed, axis=0), axis=1))])
    spline = interpolate.CubicSpline(t, closed, bc_type='periodic')
    fine_t = np.linspace(0, t[-1], 40 * k * 20, endpoint=False)
    fine = spline(fine_t)
    s_fine = _arc_lengths(fine)
    n = int(round(s_fine[-1] / spacing))
    s_new = np.linspace(0, s_fine[-1], n, endpoint=False)
    t_new = np.interp(s_new, s_fine, np.concatenate([fine_t, [t[-1]]]))
    d1, d2 = spline(t_new, 1), spline(t_new, 2)
    curvature = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(d1[:, 0], d1[:, 1]) ** 3
    return spline(t_new), curvature, fingers


def _insert_features(config, rng, pts):
    """Replace control points by hairpin fingers and chicanes. Returns the new control points (K', 2) and the
    fingers [(base (2,), tip centre (2,), radius)] (their corridors are narrowed so the legs stay apart)."""
    k = len(pts)
    kinds = ['hairpin'] * config.n_hairpins + ['chicane'] * config.n_chicanes
    slots = rng.choice(k, size=min(len(kinds), k), replace=False)
    extra = {}
    fingers = []
    for kind, i in zip(kinds, slots):
        p = pts[i]
        t = pts[(i + 1) % k] - pts[i - 1]
        t /= np.linalg.norm(t)
        n = np.array([-t[1], t[0]])
        if kind == 'hairpin':
            r = rng.uniform(*config.hairpin_radius)
            depth = rng.uniform(*config.hairpin_depth)
            u = n * rng.choice((-1.0, 1.0))  # into the loop or out of it
            centre = p + depth * u
            phi = np.linspace(0, np.pi, 5)[1:-1]
            arc = centre + r * (-np.cos(phi)[:, None] * t + np.sin(phi)[:, None] * u)
            legs_in = p - r * t + np.outer([0.0, 0.5, 1.0], depth * u)
            legs_out = p + r * t + np.outer([1.0, 0.5, 0.0], depth * u)
            extra[i] = np.vstack([legs_in, arc, legs_out])
            fingers.append((p, centre, r))
        else:
            off = rng.uniform(*config.chicane_offset)
            length = rng.uniform(*config.chicane_length)
            side = rng.choice((-1.0, 1.0))
            extra[i] = np.vstack([p - 0.5 * length * t - 0.5 * side * off * n,
                                  p + 0.5 * length * t + 0.5 * side * off * n])
    out = np.vstack([extra.get(i, pts[i:i + 1]) for i in range(k)])
    return out, fingers


def _half_width_profile(config, rng, s, length):
    """Half-width h(s) [m] at arc lengths s: a random periodic series spanning [min_width, max_width] / 2."""
    profile = np.zeros_like(s)
    for m in range(1, config.width_harmonics + 1):
        profile += rng.normal(0, 1.0 / m) * np.cos(2 * np.pi * m * s / length + rng.uniform(0, 2 * np.pi))
    span = profile.max() - profile.min()
    unit = (profile - profile.min()) / span if span > 0 else np.zeros_like(s)
    return 0.5 * (config.min_width + (config.max_width - config.min_width) * unit)


def _loop_stays_apart(points, half_width, config, s, length, stride):
    """Whether distant parts of the loop keep both corridors, both walls and wall_gap between them."""
    p, h, ss = points[::stride], half_width[::stride], s[::stride]
    dist = spatial.distance.cdist(p, p)
    need = h[:, None] + h[None, :] + 2 * config.wall_thickness + config.wall_gap
    along = np.abs(ss[:, None] - ss[None, :])
    along = np.minimum(along, length - along)
    return not np.any((dist < need) & (along > 0.5 * np.pi * need))


def _segment_distances(points, a, b):
    """Distance [m] from each point (N, 2) to the segment a-b."""
    ab = b - a
    f = np.clip(((points - a) @ ab) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
    return np.hypot(*(points - (a + f[:, None] * ab)).T)


def _rect_distances(points, rect):
    """Distance [m] from each point (N, 2) to an oriented rectangle (0 inside)."""
    c, s = np.cos(rect.yaw), np.sin(rect.yaw)
    dx, dy = points[:, 0] - rect.cx, points[:, 1] - rect.cy
    u = np.abs(c * dx + s * dy) - 0.5 * rect.length
    v = np.abs(-s * dx + c * dy) - 0.5 * rect.width
    return np.hypot(np.maximum(u, 0), np.maximum(v, 0)) + np.minimum(np.maximum(u, v), 0)


def _rect_outline(rect, per_side=8):
    """(4 * per_side, 2) points along the rectangle's boundary [m]."""
    corners = rect.corners()
    f = np.linspace(0, 1, per_side, endpoint=False)[:, None]
    return np.vstack([a + f * (b - a) for a, b in zip(corners, np.roll(corners, -1, axis=0))])


def _inside_corridor(query, points, half_width):
    """Whether every query point (M, 2) lies within half_width[k] of some centre-line point k."""
    dist = spatial.distance.cdist(query, points)
    return bool(np.all(np.min(dist - half_width[None, :], axis=1) <= 0))


def _place_obstacles(config, rng, points, half_width, tangent, normal):
    """Random bumps and boxes [(kind, Rect)] that leave min_width / 2 of clearance all along the centre line."""
    placed = []
    clearance = 0.5 * config.min_width
    wanted = [('bump', config.n_bumps), ('box', config.n_boxes), ('narrow', config.n_narrow_bumps)]
    gap = config.narrow_gap
    for kind, count in wanted:
        tries = 0
        done = 0
        if kind == 'narrow':
            # depth 2 h - gap from the wall, short of the centre line by 5 cm at least
            roomy = np.flatnonzero((2 * half_width - gap >= config.bump_depth[0]) & (half_width <= gap - 0.05))
        else:
            least = config.bump_depth[0] if kind == 'bump' else config.box_size[0] + config.box_gap
            roomy = np.flatnonzero(half_width - clearance >= least)
        while done < count and roomy.size and tries < 40 * max(count, 1):
            tries += 1
            k = int(rng.choice(roomy))
            h = half_width[k]
            side = rng.choice((-1.0, 1.0))
            yaw = float(np.arctan2(tangent[k, 1], tangent[k, 0]))
            if kind == 'narrow':
                across = 2 * h - gap + config.wall_thickness
                offset = h + config.wall_thickness - 0.5 * across
                length = rng.uniform(*config.bump_length)
                rect = Rect(*(float(v) for v in points[k] + side * offset * normal[k]), float(length), float(across),
                            yaw)
                # free width beside the bump at each centre-line point: its half width plus its distance to
                # the bump (the bump stays on its side of the line)
                sd = _rect_distances(points, rect)
                if sd.min() <= 0 or np.min(half_width + sd) < gap - 1e-6:
                    continue
                if any(_rect_distances(o.corners(), rect).min() < config.box_gap for _, o in placed):
                    continue
                placed.append((kind, rect))
                done += 1
                continue
            if kind == 'bump':
                room = h - clearance
                if room < config.bump_depth[0]:
                    continue
                depth = rng.uniform(config.bump_depth[0], min(config.bump_depth[1], room))
                across = depth + config.wall_thickness
                offset = h + config.wall_thickness - 0.5 * across
                length = rng.uniform(*config.bump_length)
            else:
                room = h - clearance - config.box_gap
                across = rng.uniform(config.box_size[0], min(config.box_size[1], room))
                length = rng.uniform(*config.box_size)
                offset = clearance + rng.uniform(0, room - across) + 0.5 * across
            centre = points[k] + side * offset * normal[k]
            rect = Rect(float(centre[0]), float(centre[1]), float(length), float(across), yaw)
            if _rect_distances(points, rect).min() < clearance:
                continue
            if kind == 'box' and not _inside_corridor(_rect_outline(rect), points, half_width - config.box_gap):
                continue  # a box must stand free, box_gap or more from every wall
            if any(_rect_distances(o.corners(), rect).min() < config.box_gap for _, o in placed):
                continue
            placed.append((kind, rect))
            done += 1
    return placed


def _rasterise(config, points, half_width, obstacles):
    """The OccupancyMap: free corridor, walls, occupied inside, unknown outside, then the obstacles."""
    res = config.resolution
    reach = half_width.max() + config.wall_thickness + config.border
    lo = np.floor((points.min(axis=0) - reach) / res) * res
    hi = points.max(axis=0) + reach
    width, height = (np.ceil((hi - lo) / res)).astype(int)
    origin = (float(lo[0]), float(lo[1]), 0.0)
    grid = OccupancyMap(np.full((height, width), UNKNOWN, np.int8), res, origin)
    jj, ii = np.mgrid[0:height, 0:width]
    x, y = grid.cell_to_world(ii.ravel(), jj.ravel())
    dist, nearest = spatial.cKDTree(points).query(np.stack([x, y], axis=1))
    h = half_width[nearest]
    free = (dist <= h).reshape(height, width)
    band = (dist <= h + config.wall_thickness).reshape(height, width)
    data = np.full((height, width), UNKNOWN, np.int8)
    data[band] = OCCUPIED
    data[free] = FREE
    labels, _ = ndimage.label(~band)
    border_labels = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    inside = (labels > 0) & ~np.isin(labels, border_labels)
    data[inside] = OCCUPIED
    grid = grid.with_data(data)
    if obstacles:
        grid = paint(grid, rectangle_mask(grid, [rect for _, rect in obstacles]), OCCUPIED)
    return grid


def generate_track(rng, config=TrackConfig()):
    """A random Track drawn with `rng` (np.random.Generator); raises TrackGenerationError when none fits."""
    config.validate()
    spacing = 0.5 * config.resolution
    stride = max(int(round(0.1 / spacing)), 1)
    for _ in range(max(config.max_attempts, 1)):
        points, curvature, fingers = _candidate_centerline(config, rng, spacing)
        radius = 1.0 / np.maximum(np.abs(curvature), 1e-9)
        if radius.min() < config.min_turn_radius or radius.min() > config.sharp_turn_radius:
            continue
        if radius.max() < config.gentle_turn_radius:
            continue
        s = _arc_lengths(points)
        length = s[-1]
        s = s[:-1]
        half_width = _half_width_profile(config, rng, s, length)
        for base, centre, r in fingers:
            # the legs of a hairpin are 2 r apart: both corridors, both walls and wall_gap fit between them
            near = _segment_distances(points, base, centre) <= r + 0.5
            cap = max(r - config.wall_thickness - 0.5 * config.wall_gap - 0.05, 0.5 * config.min_width)
            half_width[near] = np.minimum(half_width[near], cap)
        if not _loop_stays_apart(points, half_width, config, s, length, stride):
            continue
        break
    else:
        raise TrackGenerationError(f'no track satisfied the constraints in {config.max_attempts} attempts')

    direction = config.direction or DIRECTIONS[int(rng.integers(2))]
    x, y = points[:, 0], points[:, 1]
    counterclockwise = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0
    if counterclockwise != (direction == 'counterclockwise'):
        points, half_width, curvature = points[::-1].copy(), half_width[::-1].copy(), -curvature[::-1]
    tangent = np.roll(points, -1, axis=0) - np.roll(points, 1, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    normal = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)

    obstacles = _place_obstacles(config, rng, points, half_width, tangent, normal)
    grid = _rasterise(config, points, half_width, obstacles)

    # start where the line is nearly straight for 1.5 m either side and nothing is within the corridor width
    window = max(int(round(1.5 / spacing)), 1)
    straightness = ndimage.maximum_filter1d(np.abs(curvature), 2 * window + 1, mode='wrap')
    obstacle_clear = np.ones(len(points), bool)
    for _, rect in obstacles:
        obstacle_clear &= _rect_distances(points, rect) > 2.0
    candidates = np.flatnonzero(obstacle_clear & (straightness <= np.quantile(straightness, 0.3)))
    if candidates.size == 0:
        candidates = np.array([int(np.argmin(straightness))])
    k0 = int(rng.choice(candidates))
    start = np.array([points[k0, 0], points[k0, 1], np.arctan2(tangent[k0, 1], tangent[k0, 0])])
    order = np.roll(np.arange(len(points)), -k0)
    return Track(grid, start, points[order], half_width[order], curvature[order], direction, obstacles)


HARD_TRACK = TrackConfig(min_width=1.2, max_width=2.0, min_turn_radius=1.1, n_hairpins=1, n_chicanes=1,
                         n_bumps=2, n_narrow_bumps=2, width_harmonics=8, max_attempts=1000)
"""The hard cases together: 1.2-2.0 m corridors changing width often, a hairpin (centre-line radius 1.1-1.5 m),
a chicane, two bumps leaving 0.85 m and two ordinary ones (tools/make_track --hard, benchmarks/bench_tracks)."""
