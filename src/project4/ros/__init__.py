"""The thin ROS layer: node classes, message conversions and parameter loading.

Only this subpackage imports rospy. Each `<name>_node.py` holds one node class and a `main()` that the
matching `scripts/<name>` entry calls.

Importing it makes numpy's BLAS single-threaded in this process (unless the caller's environment says
otherwise): the nodes share 2 cores, and an idle OpenBLAS worker thread spins between the small matrix
products of every scan (in the scan matcher node it took most of the node's CPU).
This has to run before numpy is first imported, and rospy and the message packages import it (genpy), which
is why it lives here and not in the nodes: scripts/ import project4.ros.<name>_node first. The variables stay
in this process's environment, so processes it starts (roslaunch in the tools) inherit them.
"""
import os as _os

for _name in ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS'):
    _os.environ.setdefault(_name, '1')
