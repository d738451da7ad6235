#!/usr/bin/env python3
"""The nodes' real cost: process CPU per input message with ROS, on a recorded lap played at rate 1.

1. Records (once; cached under out/bench/node_bags/ keyed by the recording's inputs) a bag with the
   project's simulator: the course track (maps/mymap.yaml), one lap of the centre line at --speed m/s (a
   pure-pursuit driver steered by /ground_truth/odom), 1081-beam scans at 40 Hz, the stack's odometry (the
   laser_scan_matcher node with laser_scan_matcher.launch's settings: its tf odom -> base_link and /odom),
   /tf_static base_link -> laser, /wheel_encoders, /imu and /ground_truth/odom. The simulator's CPU per
   simulated second is measured on that run.
2. Plays the bag (`rosbag play --clock`, /use_sim_time) at rate 1 into each node alone, each on a ROS
   master of its own, and reports per node: CPU per input message [ms] from the node process's utime +
   stime (children included, /proc/<pid>/stat) over the play, messages in against messages the node took
   (its callback ran) and outputs it produced, and its own accuracy where it has one:
   - amcl (config/localization.yaml; /particlecloud subscribed, as rviz does): an update per scan
     (/amcl_pose), position RMSE / max and yaw RMSE / max against ground truth;
   - laser_scan_matcher (/scan only, use_imu and use_odom false): a match per scan (/odom), drift;
   - slam (config/slam.yaml with slam.launch's scan-matcher settings, default particle count);
   - odometry (wheel encoders): an /odom per encoder message, drift.
Writes out/bench/bench_nodes.json and prints a table. Usage:
  tools/in_workspace python benchmarks/bench_nodes.py [--nodes amcl,laser_scan_matcher,slam,odometry]
                                                      [--speed 2.0] [--record] [--out out/bench/bench_nodes.json]
                                                      [--profile DIR]
Diagnostics: --profile DIR samples each node with py-spy (when on PATH); environment P4_BENCH_THREADS=FILE
prints the node's CPU per thread, P4_BENCH_CPROFILE=FILE writes a cProfile of every thread of the node (wall
times, so only call counts and single-threaded parts mean much), P4_BENCH_KEEP_LOGS=1 keeps the runs' logs.
"""
import argparse
import datetime
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np
import yaml

from project4.evaluation.process_usage import cpu_seconds
from project4.evaluation.results import command_line, cpu_model, current_commit, metric, write_result

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MAP = os.path.join(ROOT, 'maps', 'mymap.yaml')
START = (-3.5, 12.0, 0.0)
SEED = 1
RECORD_VERSION = 2          # bump when what the recording holds changes
RECORDED = ['/scan', '/tf', '/tf_static', '/ground_truth/odom', '/wheel_encoders', '/imu', '/odom', '/clock']
DRIVE_TOPIC = '/vesc/high_level/ackermann_cmd_mux/input/nav_0'
TICKS = os.sysconf('SC_CLK_TCK')
PLAY_DELAY = 3.0            # [s wall] rosbag play waits after advertising, for the node to connect

# per node: module, class and callback of its input (counted by the wrapper), input topic, topics played,
# topics recorded from it, parameter file, extra private parameters, remaps, map_server needed
NODES = {
    'amcl': dict(module='project4.ros.amcl_node', cls='AmclNode', callback='on_scan', input='/scan',
                 play=['/scan', '/tf', '/tf_static'], outputs=['/amcl_pose', '/particlecloud'],
                 params='config/localization.yaml', extra={'random_seed': SEED}, remaps=[], map_server=True),
    'laser_scan_matcher': dict(module='project4.ros.scan_matcher_node', cls='ScanMatcherNode', callback='on_scan',
                               input='/scan', play=['/scan', '/tf_static'], outputs=['/odom'],
                               params='config/laser_scan_matcher.yaml',
                               extra={'use_imu': False, 'use_odom': False, 'use_vel': True, 'publish_tf': True},
                               remaps=['odom:=/odom', 'pose2D:=/pose2D'], map_server=False),
    'slam': dict(module='project4.ros.slam_node', cls='SlamNode', callback='on_scan', input='/scan',
                 play=['/scan', '/tf', '/tf_static'], outputs=['/map', '/slam/trajectory'],
                 params='config/slam.yaml',
                 extra={'save_on_shutdown': '', 'random_seed': SEED, 'use_initial_pose': True,
                        'initial_pose_x': START[0], 'initial_pose_y': START[1], 'initial_pose_a': START[2],
                        'srr': 0.01, 'srt': 0.02, 'str': 0.01, 'stt': 0.02, 'degeneracy_min_eigenvalue': 10.0},
                 remaps=[], map_server=False),
    'odometry': dict(module='project4.ros.odometry_node', cls='OdometryNode', callback='on_encoders',
                     input='/wheel_encoders', play=['/wheel_encoders', '/imu'], outputs=['/odom'],
                     params='config/odometry.yaml', extra={'use_imu': False, 'publish_tf': True}, remaps=[],
                     map_server=False),
}
TARGETS = {   # issue 24
    ('amcl', 'cpu_ms_per_update'): 1.85, ('amcl', 'dropped'): 0, ('amcl', 'rmse_m'): 0.03,
    ('laser_scan_matcher', 'cpu_ms_per_input'): 2.0, ('laser_scan_matcher', 'dropped'): 0,
    ('slam', 'dropped'): 0,
}

# the node, its input callback counted: argv = module class callback count_file ros-args...
WRAPPER = '''
import atexit, importlib, json, os, sys
import project4.ros
mod_name, cls_name, cb_name, count_file = sys.argv[1:5]
sys.argv = ['node'] + sys.argv[5:]
mod = importlib.import_module(mod_name)
cls = getattr(mod, cls_name)
original = getattr(cls, cb_name)
count = [0]
def counted(self, msg):
    count[0] += 1
    return original(self, msg)
setattr(cls, cb_name, counted)
def write():
    with open(count_file, 'w') as f:
        json.dump({'consumed': count[0]}, f)
atexit.register(write)
threads_file = os.environ.get('P4_BENCH_THREADS')
if threads_file:          # native thread id -> what the thread runs, for the per-thread CPU
    import threading
    seen = {threading.get_native_id(): 'main'}
    thread_run = threading.Thread.run
    def named_run(self):
        seen[threading.get_native_id()] = f'{self.name} {getattr(self, "_target", None) or type(self).__name__}'
        thread_run(self)
    threading.Thread.run = named_run
    def write_threads():
        with open(threads_file, 'w') as f:
            json.dump(seen, f)
    atexit.register(write_threads)
profile_file = os.environ.get('P4_BENCH_CPROFILE')
if profile_file:          # every thread profiled (cProfile's own hook is per thread)
    import cProfile, pstats, threading
    profiles = []
    run = threading.Thread.run
    def profiled_run(self):
        p = cProfile.Profile()
        profiles.append(p)
        p.runcall(run, self)
    threading.Thread.run = profiled_run
    main_profile = cProfile.Profile()
    profiles.append(main_profile)
    def dump():
        stats = pstats.Stats(*profiles)
        stats.dump_stats(profile_file)
    atexit.register(dump)
    main_profile.runcall(mod.main)
else:
    mod.main()
'''

# the recording's driver: pure pursuit on the centre line from /ground_truth/odom, one lap, then stop
DRIVER = '''
import sys, time
import numpy as np
import rospy
from ackermann_msgs.msg import AckermannDriveStamped
from nav_msgs.msg import Odometry
from project4.control.pure_pursuit import PurePursuit, PurePursuitConfig
from project4.maps.course_track import centerline
from project4.ros.conversions import pose_to_array
speed, lap = float(sys.argv[1]), float(sys.argv[2])
rospy.init_node('bench_driver')
line = centerline(0.1)
pursuit = PurePursuit(line, PurePursuitConfig(wheelbase=0.325, ld_min=1.0, ld_gain=0.0, ld_max=1.0,
                                              max_steering=0.34))
state = {'pose': None, 'travel': 0.0}
def on_truth(msg):
    p = pose_to_array(msg.pose.pose)
    if state['pose'] is not None:
        state['travel'] += float(np.hypot(*(p[:2] - state['pose'][:2])))
    state['pose'] = p
rospy.Subscriber('/ground_truth/odom', Odometry, on_truth, queue_size=100)
pub = rospy.Publisher(sys.argv[3], AckermannDriveStamped, queue_size=1)
while state['pose'] is None and not rospy.is_shutdown():
    time.sleep(0.05)
rate = rospy.Rate(20)
while not rospy.is_shutdown() and state['travel'] < lap:
    cmd = AckermannDriveStamped()
    cmd.drive.speed, cmd.drive.steering_angle = speed, pursuit.command(state['pose'], speed).steering
    pub.publish(cmd)
    rate.sleep()
for _ in range(5):
    pub.publish(AckermannDriveStamped())
    rospy.sleep(0.1)
'''


# ---- processes ---------------------------------------------------------------------------------------
def thread_cpu(pid):
    """{native thread id: utime + stime [s]} of the threads of process pid (since they started)."""
    out = {}
    for tid in os.listdir(f'/proc/{pid}/task'):
        try:
            with open(f'/proc/{pid}/task/{tid}/stat') as f:
                fields = f.read().rsplit(')', 1)[1].split()
            out[int(tid)] = (int(fields[11]) + int(fields[12])) / TICKS
        except OSError:
            pass
    return out


class Master:
    """A rosmaster of its own (free port) and the processes started against it."""

    def __init__(self, log_dir):
        from project4.ros.free_port import free_port
        import rosgraph
        self.port = free_port()
        self.uri = f'http://127.0.0.1:{self.port}'
        self.env = dict(os.environ, ROS_MASTER_URI=self.uri, ROS_IP='127.0.0.1', ROS_LOG_DIR=log_dir,
                        PYTHONUNBUFFERED='1')
        self.env.pop('ROS_HOSTNAME', None)
        self.log_dir = log_dir
        self.procs = []
        self.start('rosmaster', ['rosmaster', '--core', '-p', str(self.port)])
        t0 = time.time()
        while not rosgraph.is_master_online(self.uri):
            if time.time() - t0 > 20:
                raise RuntimeError('rosmaster did not start')
            time.sleep(0.1)
        self.master = rosgraph.Master('/bench_nodes', master_uri=self.uri)
        self.master.setParam('/use_sim_time', True)

    def start(self, name, cmd):
        log = open(os.path.join(self.log_dir, f'{name}.log'), 'w')
        p = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=self.env, start_new_session=True,
                             cwd=ROOT)
        p.log_name = name
        self.procs.append(p)
        return p

    def load_params(self, namespace, yaml_file, extra):
        params = {}
        if yaml_file:
            with open(os.path.join(ROOT, yaml_file)) as f:
                params = yaml.safe_load(f) or {}
        params.update(extra)
        for k, v in params.items():
            self.master.setParam(f'{namespace}/{k}', v)

    def subscribed(self, topic, node):
        """Whether `node` subscribes to `topic`."""
        _, subs, _ = self.master.getSystemState()
        return any(t == topic and node in nodes for t, nodes in subs)

    def has_service(self, name):
        import rosgraph
        try:
            self.master.lookupService(name)
            return True
        except rosgraph.masterapi.Error:
            return False

    def wait(self, what, condition, timeout=60.0):
        t0 = time.time()
        while not condition():
            dead = [p.log_name for p in self.procs if p.poll() is not None]
            if dead or time.time() - t0 > timeout:
                raise RuntimeError(f'waiting for {what}: ' + (f'{dead} exited (logs in {self.log_dir})'
                                                              if dead else 'timed out'))
            time.sleep(0.1)

    def stop(self, p, timeout=15.0):
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGINT)
            try:
                p.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()

    def shutdown(self):
        for p in self.procs[::-1]:
            self.stop(p)


def node_command(spec, name, count_file):
    return [sys.executable, '-c', WRAPPER, spec['module'], spec['cls'], spec['callback'], count_file,
            f'__name:={name}'] + spec['remaps']


# ---- recording -----------------------------------------------------------------------------------------
def recording_key(speed):
    h = hashlib.sha1()
    for path in (MAP, os.path.join(ROOT, 'config', 'simulator.yaml'),
                 os.path.join(ROOT, 'config', 'laser_scan_matcher.yaml')):
        with open(path, 'rb') as f:
            h.update(f.read())
    h.update(json.dumps([RECORD_VERSION, speed, SEED, START, DRIVER]).encode())
    return h.hexdigest()[:12]


def record(speed, cache_root, force=False):
    """(bag path, metadata dict) of the lap, recorded now or read from the cache."""
    from project4.maps.course_track import centerline
    key = recording_key(speed)
    folder = os.path.join(cache_root, key)
    bag, meta_file = os.path.join(folder, 'lap.bag'), os.path.join(folder, 'meta.json')
    if not force and os.path.exists(bag) and os.path.exists(meta_file):
        with open(meta_file) as f:
            return bag, json.load(f)
    os.makedirs(folder, exist_ok=True)
    logs = tempfile.mkdtemp(prefix='bench_nodes_record_')
    line = centerline(0.1)
    lap = float(np.sum(np.hypot(*np.diff(np.vstack([line, line[:1]]), axis=0).T)))
    m = Master(logs)
    try:
        m.load_params('/simulator', 'config/simulator.yaml', {
            'map_file': MAP, 'initial_pose_x': START[0], 'initial_pose_y': START[1], 'initial_pose_a': START[2],
            'real_time_factor': 1.0, 'random_seed': SEED, 'sync_topic': '/odom', 'publish_odom_tf': False})
        m.load_params('/laser_scan_matcher', 'config/laser_scan_matcher.yaml', {
            'use_imu': True, 'use_odom': False, 'use_vel': True, 'publish_tf': True})
        sim = m.start('simulator', ['rosrun', 'project4', 'simulator', '__name:=simulator'])
        m.start('laser_scan_matcher', ['rosrun', 'project4', 'laser_scan_matcher', '__name:=laser_scan_matcher',
                                       'imu/data:=/imu', 'odom:=/odom', 'pose2D:=/pose2D'])
        partial = os.path.join(folder, 'lap.partial.bag')
        rec = m.start('record', ['rosbag', 'record', '-O', partial, '__name:=record'] + RECORDED)
        m.wait('the recorder', lambda: all(m.subscribed(t, '/record') for t in RECORDED[:2]))
        m.wait('the scan matcher', lambda: m.subscribed('/scan', '/laser_scan_matcher'))
        time.sleep(1.0)
        cpu0, wall0 = cpu_seconds(sim.pid), time.time()
        driver = m.start('driver', [sys.executable, '-c', DRIVER, str(speed), str(lap), DRIVE_TOPIC])
        driver.wait(timeout=lap / speed * 4 + 60)
        sim_cpu, wall = cpu_seconds(sim.pid) - cpu0, time.time() - wall0
        time.sleep(0.5)
        m.stop(rec)
    finally:
        m.shutdown()
    trim(partial, bag)
    os.remove(partial)
    import rosbag
    with rosbag.Bag(bag) as b:
        info = b.get_type_and_topic_info().topics
        truth = [msg.header.stamp.to_sec() for _, msg, _ in b.read_messages(topics=['/ground_truth/odom'])]
    sim_seconds = truth[-1] - truth[0]
    meta = {'key': key, 'speed_mps': speed, 'lap_m': round(lap, 2), 'seed': SEED,
            'recorded': datetime.datetime.now().isoformat(timespec='seconds'),
            'messages': {t: info[t].message_count for t in info},
            'simulator_cpu_s': round(sim_cpu, 3), 'wall_s': round(wall, 2), 'sim_s': round(sim_seconds, 2),
            'simulator_cpu_per_sim_s': round(sim_cpu / max(sim_seconds, 1e-9), 4),
            'load_average': os.getloadavg()}
    with open(meta_file, 'w') as f:
        json.dump(meta, f, indent=1)
    shutil.rmtree(logs, ignore_errors=True)
    return bag, meta


def trim(source, target):
    """Copy bag `source` to `target` from its first /tf on (the scans before the odometry's first tf cannot be
    placed by any node), latched /tf_static kept."""
    import rosbag
    with rosbag.Bag(source) as src:
        first = next(t for _, _, t in src.read_messages(topics=['/tf']))
        with rosbag.Bag(target + '.tmp', 'w') as dst:
            for topic, msg, t, header in src.read_messages(return_connection_header=True):
                if t >= first or topic == '/tf_static':
                    dst.write(topic, msg, max(t, first), connection_header=header)
    os.replace(target + '.tmp', target)


# ---- playing into one node ---------------------------------------------------------------------------
def play_into(name, bag, meta, profile_dir=None):
    """Play the bag at rate 1 into node `name` alone; its figures (dict). profile_dir: also sample the node
    with py-spy (on PATH) over the play, into profile_dir/<name>.txt (collapsed stacks, every thread)."""
    spec = NODES[name]
    logs = tempfile.mkdtemp(prefix=f'bench_nodes_{name}_')
    out_bag = os.path.join(logs, 'out.bag')
    count_file = os.path.join(logs, 'count.json')
    m = Master(logs)
    try:
        m.load_params(f'/{name}', spec['params'], spec['extra'])
        if spec['map_server']:
            m.start('map_server', ['rosrun', 'project4', 'map_server', MAP])
            m.wait('static_map', lambda: m.has_service('/static_map'))   # amcl's retries sleep in ROS time
        node = m.start(name, node_command(spec, name, count_file))
        rec = m.start('record', ['rosbag', 'record', '-O', out_bag, '__name:=record'] + spec['outputs'])
        m.wait(f'{name} on {spec["input"]}', lambda: m.subscribed(spec['input'], f'/{name}'), timeout=90)
        m.wait('the recorder', lambda: all(m.subscribed(t, '/record') for t in spec['outputs']))
        time.sleep(1.0)
        load = os.getloadavg()
        cpu0, wall0 = cpu_seconds(node.pid), time.time()
        play = m.start('play', ['rosbag', 'play', '--clock', '-q', '-d', str(PLAY_DELAY), bag, '--topics']
                       + spec['play'])
        spy = None
        if profile_dir:
            os.makedirs(profile_dir, exist_ok=True)
            spy = m.start('py-spy', ['py-spy', 'record', '--gil', '-f', 'raw', '-r', '250', '-o',
                                     os.path.join(os.path.abspath(profile_dir), f'{name}.txt'), '--pid',
                                     str(node.pid)])
        threads = {}
        while play.poll() is None:       # threads end with their connection: keep their last figure
            if os.environ.get('P4_BENCH_THREADS'):
                threads.update(thread_cpu(node.pid))
            time.sleep(0.5)
        if spy is not None:
            m.stop(spy)
        time.sleep(1.0)          # the last messages drain
        cpu = cpu_seconds(node.pid) - cpu0
        threads.update(thread_cpu(node.pid))
        wall = time.time() - wall0
        m.stop(node)
        time.sleep(0.5)
        m.stop(rec)
    finally:
        m.shutdown()
    with open(count_file) as f:
        consumed = json.load(f)['consumed']
    n_in = meta['messages'][spec['input']]
    if '/tf' in spec['play']:
        n_in = scans_with_odometry(bag)   # the last scans of the recording may have no odometry tf yet
    if os.environ.get('P4_BENCH_THREADS') and os.path.exists(os.environ['P4_BENCH_THREADS']):
        with open(os.environ['P4_BENCH_THREADS']) as f:
            names = json.load(f)
        print(f'{name}: CPU [s] per thread since start:', flush=True)
        for tid, seconds in sorted(threads.items(), key=lambda kv: -kv[1]):
            print(f'  {seconds:7.3f}  {names.get(str(tid), tid)}')
    result = {'messages_in': n_in, 'consumed': consumed, 'dropped': n_in - consumed,
              'cpu_s': round(cpu, 3), 'wall_s': round(wall, 2), 'cpu_ms_per_input': round(1e3 * cpu / n_in, 3),
              'load_average_before': [round(v, 2) for v in load]}
    import rosbag
    with rosbag.Bag(out_bag) as b:
        outputs = {t: [(msg.header.stamp.to_sec() if hasattr(msg, 'header') else 0.0, msg)
                       for _, msg, _ in b.read_messages(topics=[t])] for t in spec['outputs']}
    result['outputs'] = {t: len(v) for t, v in outputs.items()}
    truth = read_truth(bag)
    if name == 'amcl':
        n = len(outputs['/amcl_pose'])
        result['updates'] = n
        result['cpu_ms_per_update'] = round(1e3 * cpu / max(n, 1), 3)
        result['dropped'] = n_in - n     # a scan without an update counts as dropped
        result.update(pose_errors(outputs['/amcl_pose'], truth))
        result['missed_stamps'] = missed(bag, spec['input'], [s for s, _ in outputs['/amcl_pose']])
    elif name == 'slam':
        paths = outputs['/slam/trajectory']
        result['updates'] = len(paths[-1][1].poses) if paths else 0     # the trajectory has a pose per update
        result['cpu_ms_per_update'] = round(1e3 * cpu / max(result['updates'], 1), 3)
    elif name in ('laser_scan_matcher', 'odometry'):
        n = len(outputs['/odom'])
        result['updates'] = n
        if name == 'laser_scan_matcher':
            result["dropped"] = n_in - n
        result.update(drift(outputs['/odom'], truth))
    if os.environ.get('P4_BENCH_KEEP_LOGS'):
        result['logs'] = logs
    else:
        shutil.rmtree(logs, ignore_errors=True)
    return result


def missed(bag, topic, stamps, limit=20):
    """The first `limit` stamps [s, bag time from its start] of `topic` messages with no output at their stamp."""
    import rosbag
    with rosbag.Bag(bag) as b:
        t0 = b.get_start_time()
        ins = [msg.header.stamp.to_sec() for _, msg, _ in b.read_messages(topics=[topic])]
    have = {round(s, 4) for s in stamps}
    return [round(s - t0, 3) for s in ins if round(s, 4) not in have][:limit]


def scans_with_odometry(bag):
    """How many /scan messages are stamped no later than the last /tf odom -> base_link."""
    import rosbag
    with rosbag.Bag(bag) as b:
        last = max(t.header.stamp.to_sec() for _, msg, _ in b.read_messages(topics=['/tf']) for t in msg.transforms)
        return sum(msg.header.stamp.to_sec() <= last for _, msg, _ in b.read_messages(topics=['/scan']))


def read_truth(bag):
    """(stamps (n,), poses (n, 3) unwrapped yaw) of /ground_truth/odom."""
    import rosbag
    from project4.ros.conversions import pose_to_array
    with rosbag.Bag(bag) as b:
        rows = [(msg.header.stamp.to_sec(), *pose_to_array(msg.pose.pose))
                for _, msg, _ in b.read_messages(topics=['/ground_truth/odom'])]
    a = np.array(sorted(rows))
    a[:, 3] = np.unwrap(a[:, 3])
    return a[:, 0], a[:, 1:]


def truth_at(truth, stamps):
    t, p = truth
    return np.stack([np.interp(stamps, t, p[:, i]) for i in range(3)], axis=1)


def pose_errors(poses, truth):
    from project4.geometry import wrap_angle
    from project4.ros.conversions import pose_to_array
    if not poses:
        return {}
    stamps = np.array([s for s, _ in poses])
    est = np.array([pose_to_array(msg.pose.pose) for _, msg in poses])
    ref = truth_at(truth, stamps)
    e = np.hypot(*(est[:, :2] - ref[:, :2]).T)
    yaw = np.degrees(np.abs(wrap_angle(est[:, 2] - ref[:, 2])))
    return {'rmse_m': round(float(np.sqrt(np.mean(e ** 2))), 4), 'max_m': round(float(e.max()), 4),
            'yaw_rmse_deg': round(float(np.sqrt(np.mean(yaw ** 2))), 3), 'yaw_max_deg': round(float(yaw.max()), 3)}


def drift(odoms, truth):
    """End-point drift of an odometry (its first pose aligned with ground truth): % of distance, deg."""
    from project4.geometry import compose, inverse, wrap_angle
    from project4.ros.conversions import pose_to_array
    if len(odoms) < 2:
        return {}
    stamps = np.array([s for s, _ in odoms])
    est = np.array([pose_to_array(msg.pose.pose) for _, msg in odoms])
    ref = truth_at(truth, stamps)
    offset = compose(ref[0], inverse(est[0]))                 # odom frame in the map frame
    aligned = np.array([compose(offset, p) for p in est])
    e = np.hypot(*(aligned[:, :2] - ref[:, :2]).T)
    dist = float(np.sum(np.hypot(*np.diff(ref[:, :2], axis=0).T)))
    return {'distance_m': round(dist, 2), 'end_error_m': round(float(e[-1]), 4),
            'max_error_m': round(float(e.max()), 4),
            'drift_pct': round(100.0 * float(e[-1]) / max(dist, 1e-9), 3),
            'heading_drift_deg': round(float(np.degrees(abs(wrap_angle(aligned[-1, 2] - ref[-1, 2])))), 3)}


# ---- report --------------------------------------------------------------------------------------------
def figures(results, meta):
    rows = []
    for (node, key), target in TARGETS.items():
        if node in results and key in results[node]:
            value = results[node][key]
            met = value == target if key == 'dropped' else value <= target
            rows.append({'figure': f'{node} {key}', 'value': value, 'target': target, 'met': bool(met),
                         'load_average': results[node]['load_average_before'][0]})
    rows.append({'figure': 'simulator cpu_s_per_sim_s', 'value': meta['simulator_cpu_per_sim_s'], 'target': None,
                 'met': None})
    return rows


def print_table(results, meta):
    print(f'bag: {meta["messages"].get("/scan")} scans, {meta["sim_s"]} s, {meta["speed_mps"]} m/s, lap '
          f'{meta["lap_m"]} m (recorded {meta["recorded"]}); simulator {1e3 * meta["simulator_cpu_per_sim_s"]:.0f} '
          f'ms CPU per simulated second (load {meta["load_average"][0]:.2f} then)')
    print(f'{"node":20s} {"in":>6s} {"took":>6s} {"out":>6s} {"drop":>5s} {"ms/in":>7s} {"ms/out":>7s}  '
          f'{"load":>5s}  accuracy')
    for name, r in results.items():
        acc = ''
        if 'rmse_m' in r:
            acc = (f'RMSE {100 * r["rmse_m"]:.1f} cm, max {100 * r["max_m"]:.1f} cm, yaw RMSE '
                   f'{r["yaw_rmse_deg"]:.2f} deg (max {r["yaw_max_deg"]:.2f})')
        elif 'drift_pct' in r:
            acc = (f'drift {r["drift_pct"]:.2f} % of {r["distance_m"]:.0f} m, heading {r["heading_drift_deg"]:.2f} '
                   f'deg, max {100 * r["max_error_m"]:.1f} cm')
        updates = r.get('updates', r['consumed'])
        print(f'{name:20s} {r["messages_in"]:6d} {r["consumed"]:6d} {updates:6d} {r["dropped"]:5d} '
              f'{r["cpu_ms_per_input"]:7.2f} {1e3 * r["cpu_s"] / max(updates, 1):7.2f}  '
              f'{r["load_average_before"][0]:5.2f}  {acc}', flush=True)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--nodes', default=','.join(NODES))
    p.add_argument('--speed', type=float, default=2.0, help='[m/s] of the recorded lap')
    p.add_argument('--record', action='store_true', help='record the bag again even if cached')
    p.add_argument('--profile', default=None, metavar='DIR',
                   help='sample each node with py-spy (must be on PATH) into DIR/<node>.txt')
    p.add_argument('--out', default=os.path.join(ROOT, 'out', 'bench', 'bench_nodes.json'))
    p.add_argument('--result', default=None, help='result JSON (default benchmarks/results/bench_nodes.json)')
    args = p.parse_args(argv)
    names = [n for n in args.nodes.split(',') if n]
    unknown = set(names) - set(NODES)
    if unknown:
        p.error(f'unknown nodes {sorted(unknown)}; known: {", ".join(NODES)}')
    load0 = os.getloadavg()
    bag, meta = record(args.speed, os.path.join(ROOT, 'out', 'bench', 'node_bags'), args.record)
    results = {}
    for name in names:
        results[name] = play_into(name, bag, meta, args.profile)
        print(f'{name}: {json.dumps(results[name])}', flush=True)
    print_table(results, meta)
    report = {'benchmark': 'bench_nodes', 'command': 'tools/in_workspace python benchmarks/bench_nodes.py '
              + ' '.join(argv if argv is not None else sys.argv[1:]),
              'commit': current_commit(), 'date': datetime.datetime.now().isoformat(timespec='seconds'),
              'cpu_model': cpu_model(), 'cpus': os.cpu_count(), 'load_average_start': load0,
              'load_average_end': os.getloadavg(), 'bag': meta, 'nodes': results, 'figures': figures(results, meta)}
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    tmp = args.out + '.tmp'
    with open(tmp, 'w') as f:
        json.dump(report, f, indent=1)
    os.replace(tmp, args.out)
    print(f'wrote {args.out}')
    print('result', write_result('bench_nodes', result_rows(results, meta), command_line(), args.result))
    return 0


UNITS = {'cpu_ms_per_update': 'ms', 'cpu_ms_per_input': 'ms', 'dropped': 'scans', 'rmse_m': 'm'}
ANCHORS = {('amcl', 'cpu_ms_per_update'): ('ROS amcl', 3.7), ('amcl', 'rmse_m'): ('ROS amcl', 0.055),
           ('laser_scan_matcher', 'cpu_ms_per_input'): ('CSM laser_scan_matcher', 4.0)}


def result_rows(results, meta):
    """Metric rows (project4.evaluation.results): each node's targets, and the simulator's CPU."""
    rows = []
    for (node, key), target in TARGETS.items():
        if node in results and key in results[node]:
            rows.append(metric('Nodes', f'{node}: {key}', results[node][key], UNITS[key],
                               target=('== ' if key == 'dropped' else '<= ') + f'{target:g}',
                               anchor=ANCHORS.get((node, key)),
                               note=f"load {results[node]['load_average_before'][0]:.1f}, rate 1"))
    for node in ('slam', 'odometry'):
        if node in results:
            rows.append(metric('Nodes', f'{node}: cpu_ms_per_input', results[node]['cpu_ms_per_input'], 'ms',
                               note=f"load {results[node]['load_average_before'][0]:.1f}, rate 1"))
    rows.append(metric('Nodes', 'simulator: CPU per simulated second', 1e3 * meta['simulator_cpu_per_sim_s'], 'ms'))
    return rows


if __name__ == '__main__':
    sys.exit(main())
