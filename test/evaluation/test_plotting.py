"""The trajectory picture: a PNG is written, cropped around the trajectory, and plotting leaves no figure open."""
import numpy as np

from project4.evaluation.plotting import map_image, plot_trajectories
from project4.maps import OccupancyMap


def test_plot_trajectories_writes_a_small_png(tmp_path):
    data = np.zeros((200, 300), dtype=np.int8)
    data[0, :] = data[-1, :] = 100
    data[50:60, 50:60] = -1
    occ = OccupancyMap(data, 0.05, (-2.0, -1.0, 0.0))
    img = map_image(occ)
    assert img[0, 0] == 0.0 and img[55, 55] == 0.75 and img[100, 100] == 1.0
    t = np.linspace(0, 1, 50)
    traj = np.column_stack([2 * t, np.sin(3 * t), t])
    path = tmp_path / 'sub' / 'traj.png'
    out = plot_trajectories(occ, {'estimate': traj, 'odometry': traj + 0.1}, str(path), title='a ' * 80,
                            points=np.array([[0.5, 0.5], [np.nan, np.nan]]))
    assert out == str(path)
    head = path.read_bytes()[:8]
    assert head == b'\x89PNG\r\n\x1a\n' and 1000 < path.stat().st_size < 300_000
    import matplotlib.pyplot as plt
    assert plt.get_fignums() == []
