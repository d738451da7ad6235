"""catkin_python_setup() entry: the library lives in src/project4."""
from setuptools import setup

from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(packages=[
    'project4', 'project4.maps', 'project4.sim', 'project4.localization', 'project4.scan_matching',
    'project4.planning', 'project4.control', 'project4.mapping', 'project4.datasets', 'project4.ros',
], package_dir={'': 'src'}))
