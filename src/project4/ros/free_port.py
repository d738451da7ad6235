"""A free TCP port on 127.0.0.1, for a ROS master of one's own (tools, benchmarks, tests)."""
import socket


def free_port():
    """A port number nothing listens on now (the OS picks it; free until someone binds it)."""
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]
