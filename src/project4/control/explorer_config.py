"""Every parameter of the explorer (the follow-the-gap driver that laps the track while SLAM maps it)."""
from dataclasses import dataclass

from project4.control.follow_the_gap import FollowTheGapConfig


@dataclass(frozen=True)
class ExplorerConfig(FollowTheGapConfig):
    """FollowTheGapConfig (steering, speed, lap counting) plus when the explorer may start driving."""
    wait_for_frame: str = ''        # drive once tf wait_for_frame -> base_frame exists ('' = at once), e.g. 'map'
    tf_timeout: float = 0.0         # [s] to wait for the odometry tf at each scan (0: the latest, no wait)

    def validate(self):
        """Raise ValueError naming the first bad parameter."""
        super().validate()
        if ' ' in self.wait_for_frame:
            raise ValueError(f'wait_for_frame must be a frame id, got {self.wait_for_frame!r}')
        if not self.tf_timeout >= 0:
            raise ValueError(f'tf_timeout must be >= 0, got {self.tf_timeout!r}')
        return self
