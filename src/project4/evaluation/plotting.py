"""Pictures of localization runs: trajectories (and optionally scan endpoints) over an occupancy map.

matplotlib with the Agg backend (no display); called by tools after a run, never inside an algorithm loop.
"""
import os
import textwrap

import numpy as np


def _pyplot():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def map_image(occupancy_map):
    """(height, width) float grey levels of a map, row 0 at the bottom: free 1, occupied 0, unknown 0.75."""
    img = np.full(occupancy_map.data.shape, 0.75)
    img[occupancy_map.free] = 1.0
    img[occupancy_map.occupied] = 0.0
    return img


def plot_trajectories(occupancy_map, trajectories, path, title='', points=None, margin=3.0, dpi=110,
                      width=7.0):
    """Draw trajectories over the map and save a PNG at `path` (directories created); returns `path`.

    trajectories: {label: (K, 2 or 3) array of poses [m] in the map frame}; the first point of each gets a
    circle, the last a cross. points: optional (M, 2) world points [m] (e.g. scan endpoints) drawn as dots.
    The view is cropped to the trajectories (and points) plus `margin` [m]; the figure is `width` inches
    wide and as tall as the view's aspect needs (within 3..9 inches).
    """
    plt = _pyplot()
    x0, x1, y0, y1 = occupancy_map.extent()
    pts = [np.asarray(t, dtype=float)[:, :2] for t in trajectories.values() if len(t)]
    if points is not None and len(points):
        p = np.asarray(points, dtype=float)
        p = p[np.all(np.isfinite(p), axis=1)]
        pts.append(p)
    view = (x0, x1, y0, y1)
    if pts:
        allp = np.vstack(pts)
        lo, hi = allp.min(axis=0) - margin, allp.max(axis=0) + margin
        view = (max(lo[0], x0), min(hi[0], x1), max(lo[1], y0), min(hi[1], y1))
    aspect = (view[3] - view[2]) / max(view[1] - view[0], 1e-9)
    fig, ax = plt.subplots(figsize=(width, float(np.clip(width * aspect + 1.2, 3.0, 9.0))))
    try:
        ax.imshow(map_image(occupancy_map), cmap='gray', vmin=0.0, vmax=1.0, origin='lower',
                  extent=(x0, x1, y0, y1), interpolation='nearest')
        if points is not None and len(points):
            ax.plot(p[:, 0], p[:, 1], ',', color='tab:orange', alpha=0.6)
        for (label, traj), color in zip(trajectories.items(), ('tab:blue', 'tab:red', 'tab:green', 'tab:purple')):
            traj = np.asarray(traj, dtype=float)
            if not len(traj):
                continue
            ax.plot(traj[:, 0], traj[:, 1], '-', color=color, lw=1.5, label=label)
            ax.plot(traj[0, 0], traj[0, 1], 'o', color=color, ms=6, mfc='none')
            ax.plot(traj[-1, 0], traj[-1, 1], 'x', color=color, ms=7)
        ax.set_xlim(view[0], view[1])
        ax.set_ylim(view[2], view[3])
        ax.set_aspect('equal')
        ax.set_xlabel('x [m]')
        ax.set_ylabel('y [m]')
        if title:
            ax.set_title('\n'.join(textwrap.wrap(title, 90)), fontsize=9)
        if trajectories:
            ax.legend(loc='best', fontsize=8)
        fig.tight_layout()
        directory = os.path.dirname(os.path.abspath(path))
        os.makedirs(directory, exist_ok=True)
        fig.savefig(path, dpi=dpi)
    finally:
        plt.close(fig)
    return path
