"""Occupancy maps: the grid type, map_server's file format, and the project's track maps."""
from project4.maps.errors import MapError
from project4.maps.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap
from project4.maps.map_io import load_map, save_map
from project4.maps.distance import distance_to_obstacles
from project4.maps.server_config import MapServerConfig

__all__ = ['FREE', 'OCCUPIED', 'UNKNOWN', 'MapError', 'MapServerConfig', 'OccupancyMap', 'distance_to_obstacles', 'load_map', 'save_map']
