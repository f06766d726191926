"""ament_python package rrp3_sim (colcon build, or pip install)."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'rrp3_sim'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        (f'share/{PACKAGE}/config', glob('config/*.yaml') + glob('config/*.xml') + glob('config/*.json')),
        (f'share/{PACKAGE}/config/scenarios', glob('config/scenarios/*.yaml')),
        (f'share/{PACKAGE}/config/scenarios/other_arms', glob('config/scenarios/other_arms/*.yaml')),
        (f'share/{PACKAGE}/config/sweeps', glob('config/sweeps/*.yaml')),
        (f'share/{PACKAGE}/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='rrp3 developers',
    maintainer_email='rrp3@example.com',
    description='RRP3 plant, simulator node, recorder, experiment runner and analysis.',
    license='Apache-2.0',
    # colcon test runs pytest when it is a test extra (setuptools ignores tests_require).
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'simulator = rrp3_sim.nodes.simulator:main',
            'recorder = rrp3_sim.nodes.recorder:main',
            'rrp3-recorder = rrp3_sim.nodes.recorder:main',
            'experiment = rrp3_sim.experiment:main',
            'rrp3-experiment = rrp3_sim.experiment:main',
            'analyze = rrp3_sim.analysis.cli:main',
            'rrp3-analyze = rrp3_sim.analysis.cli:main',
            'rrp3-simulator = rrp3_sim.nodes.simulator:main',
            'rrp3-demo = rrp3_sim.demo:main',
            'sweep = rrp3_sim.sweep:main',
            'rrp3-sweep = rrp3_sim.sweep:main',
            'demo = rrp3_sim.demo:main',
            'viewer = rrp3_sim.nodes.viewer:main',
            'rrp3-viewer = rrp3_sim.nodes.viewer:main',
        ],
    },
)
