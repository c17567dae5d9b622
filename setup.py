# Copyright 2026 The salience_ros authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""ament_python package: builds with colcon on a ROS 2 Jazzy install, and with pip in a venv."""

from glob import glob
import os

from setuptools import Extension, find_packages, setup

package_name = 'salience_ros'


def tree(folder):
    """data_files entries installing ``folder`` (recursively) under share/salience_ros/."""
    entries = []
    for directory, _, files in sorted(os.walk(folder)):
        paths = sorted(os.path.join(directory, name) for name in files if not name.startswith('.'))
        if paths:
            entries.append((os.path.join('share', package_name, directory), paths))
    return entries


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*', 'bench', 'bench.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        (
            'share/' + package_name + '/config',
            sorted(glob('config/*.yaml') + glob('config/*.xml')),
        ),
        *tree('bags'),
        *tree('launch'),
    ],
    # Fused SeqSLAM kernels (C, loaded with ctypes); optional: without a compiler the
    # numpy/OpenCV path computes the same values, slower.
    ext_modules=[
        Extension(
            'salience_ros.core.seqslam._kernels',
            ['salience_ros/core/seqslam/_kernels.c'],
            depends=['salience_ros/core/_simd.h'],
            define_macros=[('SALIENCE_PYTHON_MODULE', '1')],
            extra_compile_args=['-O3', '-ffp-contract=off', '-fno-math-errno'],
            optional=True,
        ),
        Extension(
            'salience_ros.core.ucs._kernels',
            [
                'salience_ros/core/ucs/_kernels.c',
                'salience_ros/core/ucs/_matching.c',
                'salience_ros/core/ucs/_salience_steps.c',
                'salience_ros/core/ucs/_frame_terms.c',
            ],
            depends=['salience_ros/core/_simd.h', 'salience_ros/core/ucs/_population.h'],
            define_macros=[('SALIENCE_PYTHON_MODULE', '1')],
            extra_compile_args=['-O3', '-ffp-contract=off', '-fno-math-errno'],
            libraries=['m'],
            optional=True,
        ),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='salience_ros developers',
    maintainer_email='dev@salience-ros.invalid',
    description='Online SeqSLAM place recognition with UCS-learned image-region salience.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'salience-ros = salience_ros.cli:main',
            'camera_node = salience_ros.nodes.camera_node:main',
            'seqslam_node = salience_ros.nodes.seqslam_node:main',
            'replay_node = salience_ros.nodes.replay_node:main',
            'learner_node = salience_ros.nodes.learner_node:main',
        ],
    },
)
