"""map_saver: save the `map` topic (nav_msgs/OccupancyGrid) as PGM + YAML, as map_server's map_saver.

  rosrun project4 map_saver [-f basename] [--occ 65] [--free 25] [--timeout 0]

Writes basename.pgm and basename.yaml (default basename `map`) with project4.maps.save_map (temporary
files renamed into place, so an interrupted save never leaves a broken map), trinary: cells >= occ percent
black (0), known cells <= free percent white (254), the rest grey (205). As map_saver's, the YAML carries
the thresholds that read those three greys back (occupied_thresh 0.65, free_thresh 0.196). Exits 0 after
one map, 1 if it could not be saved (the reason is logged) or none came within --timeout s of wall time
(0 = wait).
"""
import argparse
import sys
import threading
import time

import rospy
from nav_msgs.msg import OccupancyGrid

from project4.maps import save_map
from project4.maps.map_io import THRESHOLD_FREE, THRESHOLD_OCCUPIED
from project4.ros.conversions import msg_to_occupancy_map
from project4.ros.interface import NodeInterface, Topic
from project4.ros.params import warn_unknown_parameters


INTERFACE = NodeInterface(
    executable='map_saver',
    summary="Saves the `map` topic as a trinary PGM + YAML, as map_server's map_saver, written atomically.",
    usage='rosrun project4 map_saver [-f basename] [--occ 65] [--free 25] [--timeout 0]',
    subscribes=(Topic('map', 'nav_msgs/OccupancyGrid', 'the map to save (the first one received)'),),
    notes='Exits 0 after one map, 1 if it could not be saved or none came within --timeout s.',
)


def parse_args(argv):
    p = argparse.ArgumentParser(prog='map_saver', description='save /map as PGM + YAML')
    p.add_argument('-f', dest='basename', default='map', help='output basename (default: map)')
    p.add_argument('--occ', type=float, default=THRESHOLD_OCCUPIED,
                   help=f'occupied threshold [percent] (default {THRESHOLD_OCCUPIED})')
    p.add_argument('--free', type=float, default=THRESHOLD_FREE, help=f'free threshold [percent] (default {THRESHOLD_FREE})')
    p.add_argument('--timeout', type=float, default=0.0, help='seconds to wait for a map (0: forever)')
    args = p.parse_args(argv)
    if not 0 <= args.free < args.occ <= 100:
        p.error(f'need 0 <= free < occ <= 100, got free {args.free}, occ {args.occ}')
    return args


def main(argv=None):
    argv = rospy.myargv(sys.argv)[1:] if argv is None else argv
    args = parse_args(argv)
    rospy.init_node('map_saver', anonymous=True)
    warn_unknown_parameters(INTERFACE.parameter_names())
    done = threading.Event()
    result = {}

    def on_map(msg):
        if done.is_set():
            return
        try:
            occupancy = msg_to_occupancy_map(msg)
        except ValueError as e:
            rospy.logwarn(f'map_saver: bad map ignored: {e}')
            return
        try:
            path = save_map(occupancy, args.basename, args.occ, args.free)
        except (OSError, ValueError) as e:
            rospy.logerr(f'map_saver: cannot save the map to {args.basename!r}: {e}')
            done.set()       # nothing else will come: /map is latched
            return
        rospy.loginfo(f'map_saver: {occupancy.width} x {occupancy.height} map at {occupancy.resolution} m/pix '
                      f'saved to {path}')
        result['path'] = path
        done.set()

    rospy.Subscriber('map', OccupancyGrid, on_map, queue_size=1)
    rospy.loginfo(f'map_saver: waiting for the map on {rospy.resolve_name("map")}')
    deadline = None if args.timeout <= 0 else time.monotonic() + args.timeout   # wall time: /clock may lag
    while not done.is_set() and not rospy.is_shutdown():
        if deadline is not None and time.monotonic() > deadline:
            rospy.logerr(f'map_saver: no map within {args.timeout} s')
            sys.exit(1)
        done.wait(0.1)
    sys.exit(0 if 'path' in result else 1)
