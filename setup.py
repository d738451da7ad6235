"""catkin_python_setup() entry: the library lives in src/project4 (every subpackage found automatically)."""
from setuptools import find_packages, setup

from catkin_pkg.python_setup import generate_distutils_setup

setup(**generate_distutils_setup(packages=find_packages('src'), package_dir={'': 'src'}))
