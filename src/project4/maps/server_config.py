"""Every parameter of map_server (ROS map_server's)."""
from dataclasses import dataclass


@dataclass(frozen=True)
class MapServerConfig:
    """map_server's parameters."""
    frame_id: str = 'map'               # frame of the published map
    yaml_filename: str = ''             # the map YAML when none is on the command line

    def validate(self):
        if not self.frame_id or self.frame_id.strip() != self.frame_id:
            raise ValueError(f'parameter frame_id must be a non-empty frame name, got {self.frame_id!r}')
