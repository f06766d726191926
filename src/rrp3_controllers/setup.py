"""ament_python package rrp3_controllers (colcon build, or pip install)."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'rrp3_controllers'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        (f'share/{PACKAGE}/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='rrp3 developers',
    maintainer_email='rrp3@example.com',
    description='Control laws for the RRP3 arm and the controller node.',
    license='Apache-2.0',
    # colcon test runs pytest when it is a test extra (setuptools ignores tests_require).
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'controller = rrp3_controllers.node:main',
            'rrp3-controller = rrp3_controllers.node:main',
        ],
    },
)
