"""The thin ROS layer: node classes, message conversions and parameter loading.

Only this subpackage imports rospy. Each `<name>_node.py` holds one node class and a `main()` that the
matching `scripts/<name>` entry calls.
"""
