"""ament_python package rrp3_description (colcon build, or pip install)."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'rrp3_description'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml', 'README.md']),
        (f'share/{PACKAGE}/config', glob('config/*.yaml')),
        (f'share/{PACKAGE}/urdf', glob('urdf/*.urdf')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='rrp3 developers',
    maintainer_email='rrp3@example.com',
    description='The RRP3 arm model: parameters, URDF, kinematics and dynamics.',
    license='Apache-2.0',
    # colcon test runs pytest when it is a test extra (setuptools ignores tests_require).
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'model_report = rrp3_description.model_report:main',
            'rrp3-model-report = rrp3_description.model_report:main',
        ],
    },
)
