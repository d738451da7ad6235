#!/usr/bin/env python3
"""Simulator node speed with ROS: simulated seconds per wall second at real_time_factor 0 (as fast as it can).

Starts its own ROS master (a free port), N subscriber processes (each takes /clock, /scan, /imu and
/ground_truth/odom, like the nodes of the stack: the simulator serializes once per message and writes once
per connection) and the simulator node on the course track, once per variant:
  before:  /clock every physics step (clock_rate 200) and rospy's queued publishers (publish_queue_size 10)
  clock:   clock_rate 100, queued publishers
  default: clock_rate 100, synchronous publishing (the defaults)
and prints the simulated time per wall second over `--seconds` of wall time after a warm-up. No consumer does
any work here, so the figure is the node's own ceiling; tools/evaluate reports what the whole stack keeps.
Writes benchmarks/results/bench_sim_node.json (project4.evaluation.results).
Usage: bench_sim_node.py [--subscribers 5] [--seconds 10] [--map maps/mymap.yaml] [--result PATH]
"""
import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time

from project4.evaluation.results import command_line, metric, write_result
from project4.ros.free_port import free_port

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VARIANTS = (('before', {'clock_rate': 200.0, 'publish_queue_size': 10}),
            ('clock', {'clock_rate': 100.0, 'publish_queue_size': 10}),
            ('default', {}))
SUBSCRIBER = '''
import rospy
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, LaserScan
rospy.init_node('bench_subscriber', anonymous=True)
for topic, kind in (('/clock', Clock), ('/scan', LaserScan), ('/imu', Imu), ('/ground_truth/odom', Odometry)):
    rospy.Subscriber(topic, kind, lambda msg: None, queue_size=10)
rospy.spin()
'''


def stop(procs):
    for p in procs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGINT)
    for p in procs:
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()


def measure(map_file, params, subscribers, seconds, warmup=3.0):
    """(sim seconds per wall second, simulated seconds) of one simulator run with `params` overrides."""
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI=f'http://127.0.0.1:{port}', ROS_IP='127.0.0.1')
    quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, start_new_session=True)
    procs = [subprocess.Popen(['rosmaster', '--core', '-p', str(port)], **quiet)]
    try:
        import rosgraph
        t0 = time.time()
        while not rosgraph.is_master_online(env['ROS_MASTER_URI']):
            if time.time() - t0 > 20:
                raise RuntimeError('rosmaster did not start')
            time.sleep(0.1)
        master = rosgraph.Master('/bench_sim_node', master_uri=env['ROS_MASTER_URI'])
        master.setParam('/use_sim_time', True)
        script = os.path.join(tempfile.mkdtemp(), 'subscriber.py')
        with open(script, 'w') as f:
            f.write(SUBSCRIBER)
        procs += [subprocess.Popen([sys.executable, script], **quiet) for _ in range(subscribers)]
        args = [f'_map_file:={map_file}', '_real_time_factor:=0', '_random_seed:=1']
        args += [f'_{k}:={v}' for k, v in params.items()]
        procs.append(subprocess.Popen(['rosrun', 'project4', 'simulator', '__name:=simulator'] + args, **quiet))
        os.environ.update(ROS_MASTER_URI=env['ROS_MASTER_URI'], ROS_IP='127.0.0.1')
        from rosgraph_msgs.msg import Clock
        import rospy
        if not rospy.core.is_initialized():
            rospy.init_node('bench_sim_node', anonymous=True, disable_signals=True)
        first = rospy.wait_for_message('/clock', Clock, timeout=60.0).clock.to_sec()
        time.sleep(warmup)
        a = rospy.wait_for_message('/clock', Clock, timeout=10.0).clock.to_sec()
        wall_a = time.time()
        time.sleep(seconds)
        b = rospy.wait_for_message('/clock', Clock, timeout=10.0).clock.to_sec()
        wall_b = time.time()
        return (b - a) / (wall_b - wall_a), b - first
    finally:
        stop(procs[::-1])


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--map', default=os.path.join(ROOT, 'maps', 'mymap.yaml'))
    p.add_argument('--subscribers', type=int, default=5)
    p.add_argument('--seconds', type=float, default=10.0)
    p.add_argument('--result', default=None, help='result JSON (default benchmarks/results/bench_sim_node.json)')
    args, _ = p.parse_known_args(argv)
    rows = []
    load = os.getloadavg()[0]
    print(f'simulator node at real_time_factor 0, {args.subscribers} subscriber processes, load average '
          f'{load:.2f} before:')
    for name, params in VARIANTS:
        # one master per variant, but rospy keeps the node of the first: re-exec per variant
        out = subprocess.run([sys.executable, __file__, '--_variant', name, '--map', args.map, '--subscribers',
                              str(args.subscribers), '--seconds', str(args.seconds)],
                             capture_output=True, text=True)
        print(f'  {name:8s} {out.stdout.strip() or out.stderr.strip().splitlines()[-1:]}', flush=True)
        words = out.stdout.split()
        value = float(words[0]) if out.returncode == 0 and words else None
        what = ', '.join(f'{k} {v}' for k, v in params.items()) or 'the defaults (clock_rate 100, synchronous)'
        rows.append(metric('Simulator', f'simulator node at real_time_factor 0, {args.subscribers} subscribers, '
                           f'{what}', value, 'sim s / wall s'))
    print('result', write_result('bench_sim_node', rows, command_line(), args.result))
    return 0 if all(r['value'] is not None for r in rows) else 1


def variant(argv):
    p = argparse.ArgumentParser()
    p.add_argument('--_variant', required=True)
    p.add_argument('--map')
    p.add_argument('--subscribers', type=int)
    p.add_argument('--seconds', type=float)
    args = p.parse_args(argv)
    params = dict(VARIANTS)[args._variant]
    rtf, _ = measure(args.map, params, args.subscribers, args.seconds)
    print(f'{rtf:6.2f} sim s / wall s  ({", ".join(f"{k} {v}" for k, v in params.items()) or "defaults"})')
    return 0


if __name__ == '__main__':
    sys.exit(variant(sys.argv[1:]) if '--_variant' in sys.argv else main())
