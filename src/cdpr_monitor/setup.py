"""ament_python package cdpr_monitor (built by colcon; see docs/build.md)."""

import os
from glob import glob

from setuptools import find_packages, setup

package_name = 'cdpr_monitor'
here = os.path.dirname(os.path.abspath(__file__))


def tree(folder, share):
    """(share/..., [files]) entries of every folder under folder (relative to this directory)."""
    top = os.path.join(here, folder)
    out = []
    for d, _, files in sorted(os.walk(top)):
        rel = os.path.relpath(d, top)
        if files:
            out.append((share if rel == '.' else share + '/' + rel,
                        sorted(os.path.relpath(os.path.join(d, f), here) for f in files)))
    return out


def rel_glob(pattern):
    """Files matching pattern, relative to this directory (setup.py runs from here)."""
    return sorted(os.path.relpath(p, here) for p in glob(os.path.join(here, pattern))
                  if os.path.isfile(p))


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/launch', rel_glob('launch/*.py')),
        # parameter files: the package's own params/ and the repository's top-level params/
        ('share/' + package_name + '/params',
         rel_glob('params/*.yaml') + rel_glob('../../params/*.yaml')),
        # ROS 2 parameter files of the nodes (--ros-args --params-file)
        ('share/' + package_name + '/params/nodes', rel_glob('../../params/nodes/*.yaml')),
        # Fast DDS reader resource limits (nodes.common.use_dds_profiles)
        ('share/' + package_name + '/params', rel_glob('../../params/*.xml')),
        # CSV tables of timed poses of the trajectory files (kind csv)
        ('share/' + package_name + '/params', rel_glob('../../params/*.csv')),
        # CASPR's model files, unchanged (cdpr_monitor.caspr; case files name caspr/models/NAME)
        *tree('../../params/caspr', 'share/' + package_name + '/params/caspr'),
    ],
    # runtime dependencies of the library and the nodes (rclpy and the message packages
    # come from ROS 2: package.xml); the tested versions are pinned in requirements/lock.txt
    install_requires=[
        'setuptools',
        'numpy>=1.26',
        'scipy>=1.11',
        'numba>=0.59',
        'PyYAML>=6.0',
        'mcap>=1.1',
        'mcap-ros2-support>=0.5',
        'rosbags>=0.10',
    ],
    extras_require={
        'figures': ['matplotlib>=3.8'],
        'test': ['pytest>=8', 'pytest-timeout', 'mpmath>=1.3', 'ruff', 'mypy'],
    },
    zip_safe=True,
    maintainer='cdpr_monitor maintainers',
    maintainer_email='cdpr-monitor@example.com',
    description='Certifies which cables of a cable-driven parallel robot are taut.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'cdpr-monitor = cdpr_monitor.cli:main',
            'winch_sim = cdpr_monitor.nodes.winch_sim:main',
            'certifier = cdpr_monitor.nodes.certifier:main',
            'recorder = cdpr_monitor.nodes.recorder:main',
            'joint_input = cdpr_monitor.nodes.joint_input:main',
            'bringup = cdpr_monitor.nodes.bringup:main',
            'trajectory_checker = cdpr_monitor.nodes.trajectory_checker:main',
            'analyze = cdpr_monitor.cli:analyze_main',
        ],
    },
)
