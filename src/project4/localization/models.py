"""The interfaces the filter asks of its models, as nav2_amcl's MotionModel / Laser plugins and Beluga's motion
and sensor model concepts declare them. Implementations are chosen by name (ODOM_MODELS, LASER_MODELS).

- A motion model samples p(x_t | x_{t-1}, u_t) for every particle (Thrun et al., "Probabilistic Robotics",
  Table 5.6, sample_motion_model_odometry).
- A laser model scores p(z_t | x_t, m) for every particle (ibid., Tables 6.1 and 6.3) and gives the fit: the
  mean log-likelihood per beam, which the recovery averages (w_slow / w_fast) and the lost regime use.
"""
from typing import Optional, Protocol, Tuple, runtime_checkable

import numpy as np

from project4.localization.beams import Beams


@runtime_checkable
class MotionModel(Protocol):
    def sample(self, particles: np.ndarray, odom_old: np.ndarray, odom_new: np.ndarray,
               rng: np.random.Generator) -> np.ndarray:
        """Particles (N, 3) [m, m, rad] in the map frame moved by the odometry increment odom_old -> odom_new
        (base_link poses in the odom frame), each with its own sampled noise."""


@runtime_checkable
class LaserModel(Protocol):
    def log_likelihood(self, particles: np.ndarray, beams: Beams, laser_pose: np.ndarray,
                       converged: bool = False) -> np.ndarray:
        """(N,) log p(z | x_i, m) of the beams from each particle x_i (map frame); laser_pose (3,) in base_link;
        converged: the cloud has converged (amcl's do_beamskip applies only then)."""

    def log_likelihood_and_fit(self, particles: np.ndarray, beams: Beams, laser_pose: np.ndarray,
                               converged: bool = False,
                               fit: bool = True) -> Tuple[np.ndarray, Optional[np.ndarray]]:
        """(log p (N,) as log_likelihood, the fit (N,) or None when fit is False) from one pass over the beams."""

    def mean_log_likelihood(self, particles: np.ndarray, beams: Beams, laser_pose: np.ndarray) -> np.ndarray:
        """(N,) the fit alone: the mean over the usable beams of log pz_k (zeros with no usable beam)."""


def require(model, interface, role):
    """model, or TypeError naming what it lacks of interface (a Protocol class) to serve as role."""
    if isinstance(model, interface):
        return model
    missing = [name for name in interface.__dict__ if callable(interface.__dict__[name])
               and not name.startswith('_') and not callable(getattr(model, name, None))]
    raise TypeError(f'{type(model).__name__} cannot be the {role}: it has no {", ".join(missing)} '
                    f'({interface.__module__}.{interface.__name__})')
