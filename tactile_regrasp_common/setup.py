# Installed by catkin (catkin_python_setup); not meant for pip.
from catkin_pkg.python_setup import generate_distutils_setup
from setuptools import setup

setup(**generate_distutils_setup(packages=['tactile_regrasp_common'], package_dir={'': 'src'}))
