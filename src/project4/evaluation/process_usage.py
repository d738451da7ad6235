"""CPU time and resident memory of running processes, read from Linux's /proc (proc(5)).

- `cpu_seconds(pid)`: utime + stime of a process and its reaped children [s];
- `resident_bytes(pid)`: its resident set size [bytes];
- `descendant_nodes(root)`: the ROS nodes (command lines with `__name:=NAME`) started below one process, e.g.
  a roslaunch, by node name;
- `UsageSampler`: a thread that samples those every `period` seconds: per node, wall time, memory and the CPU
  share (CPU seconds / wall seconds) since the previous sample.
"""
import os
import threading
import time

TICKS = os.sysconf('SC_CLK_TCK')
PAGE = os.sysconf('SC_PAGE_SIZE')


def _stat_fields(pid):
    """The fields of /proc/<pid>/stat after the command name (field 3 onwards)."""
    with open(f'/proc/{pid}/stat') as f:
        return f.read().rsplit(')', 1)[1].split()


def cpu_seconds(pid):
    """utime + stime + cutime + cstime [s] of process pid (itself and its reaped children)."""
    return sum(int(v) for v in _stat_fields(pid)[11:15]) / TICKS


def resident_bytes(pid):
    """Resident set size [bytes] of process pid (/proc/<pid>/statm, second field)."""
    with open(f'/proc/{pid}/statm') as f:
        return int(f.read().split()[1]) * PAGE


def descendant_nodes(root):
    """{node name: pid} of the descendants of process root (e.g. a roslaunch; it starts each node with
    setsid) whose command line names a ROS node (`__name:=NAME`)."""
    children = {}
    for entry in os.listdir('/proc'):
        if entry.isdigit():
            try:
                children.setdefault(int(_stat_fields(entry)[1]), []).append(int(entry))   # field 4: ppid
            except (OSError, IndexError, ValueError):
                continue                                 # the process ended meanwhile
    nodes, todo = {}, list(children.get(int(root), []))
    while todo:
        pid = todo.pop()
        todo.extend(children.get(pid, []))
        try:
            with open(f'/proc/{pid}/cmdline', 'rb') as f:
                args = f.read().decode(errors='replace').split('\0')
        except OSError:
            continue
        for a in args:
            if a.startswith('__name:='):
                nodes[a[len('__name:='):]] = pid
    return nodes


class UsageSampler:
    """Samples the nodes below process root every period [s] in a daemon thread until stop().

    rows: list of dicts (node, wall_s since start, sim_s from sim_time() or None, rss_mb, cpu_share: CPU seconds
    per wall second since the node's previous sample, None at its first). A node that restarts (new pid)
    starts again from its first sample.
    """

    def __init__(self, root, period, sim_time=None):
        self.root, self.period, self.sim_time = int(root), float(period), sim_time
        self.rows = []
        self._last = {}
        self._stop = threading.Event()
        self._t0 = time.time()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def start(self):
        self._thread.start()
        return self

    def stop(self):
        """Stop sampling (after one last sample); returns the rows."""
        self._stop.set()
        self._thread.join(timeout=5.0 + self.period)
        return self.rows

    def sample(self):
        """One sample of every node now."""
        wall = time.time()
        sim = self.sim_time() if self.sim_time is not None else None
        for name, pid in sorted(descendant_nodes(self.root).items()):
            try:
                cpu, rss = cpu_seconds(pid), resident_bytes(pid)
            except OSError:
                continue
            last = self._last.get(name)
            share = None
            if last is not None and last[0] == pid and wall > last[1]:
                share = round((cpu - last[2]) / (wall - last[1]), 4)
            self._last[name] = (pid, wall, cpu)
            self.rows.append({'node': name, 'pid': pid, 'wall_s': round(wall - self._t0, 3),
                              'sim_s': None if sim is None else round(float(sim), 3),
                              'rss_mb': round(rss / 2 ** 20, 3), 'cpu_share': share})

    def _run(self):
        while not self._stop.wait(self.period):
            self.sample()
        self.sample()
