"""Process CPU, memory and the ROS nodes started below a launcher, from /proc."""
import os
import subprocess
import sys
import time

from project4.evaluation.process_usage import UsageSampler, cpu_seconds, descendant_nodes, resident_bytes


def test_own_cpu_and_memory_are_read():
    before = cpu_seconds(os.getpid())
    t = time.process_time()
    while time.process_time() - t < 0.2:
        pass
    assert cpu_seconds(os.getpid()) - before >= 0.1
    assert resident_bytes(os.getpid()) > 10 * 2 ** 20          # a Python with numpy loaded


def test_the_nodes_below_a_launcher_are_found_by_name_and_sampled():
    # a launcher (as roslaunch) starting a node with setsid
    busy = 'import time\nt = time.time()\nwhile time.time() - t < 5: pass\n'
    launcher = ('import subprocess, sys\n'
                f'p = subprocess.Popen([sys.executable, "-c", {busy!r}, "__name:=busy_node"], start_new_session=True)\n'
                'p.wait()\n')
    proc = subprocess.Popen([sys.executable, '-c', launcher])
    try:
        deadline = time.time() + 5.0
        while 'busy_node' not in descendant_nodes(proc.pid) and time.time() < deadline:
            time.sleep(0.05)
        nodes = descendant_nodes(proc.pid)
        assert list(nodes) == ['busy_node'] and nodes['busy_node'] != proc.pid
        assert descendant_nodes(nodes['busy_node']) == {}                 # it has no nodes below it
        sampler = UsageSampler(proc.pid, 0.3).start()
        time.sleep(1.0)
        rows = sampler.stop()
        shares = [r['cpu_share'] for r in rows if r['node'] == 'busy_node' and r['cpu_share'] is not None]
        assert shares and max(shares) > 0.05                   # a busy loop (on a shared machine: a share of a core)
        assert all(r['rss_mb'] > 1.0 for r in rows)
    finally:
        for pid in descendant_nodes(proc.pid).values():
            os.kill(pid, 9)
        proc.kill()
        proc.wait()
