"""Build entry of both builds: catkin_python_setup() reads the setup() call below (package.xml's metadata,
every subpackage of src/); `pip install .` runs it through pyproject.toml, whose metadata and package list
(the ROS-free library) setuptools applies over these arguments. Without catkin_pkg (a venv without ROS)
pyproject.toml alone describes the package."""
from setuptools import find_packages, setup

try:
    from catkin_pkg.python_setup import generate_distutils_setup
except ImportError:
    setup()
else:
    setup(**generate_distutils_setup(packages=find_packages('src'), package_dir={'': 'src'}))
