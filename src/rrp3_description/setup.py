"""ament_python package rrp3_description (colcon build, or pip install)."""
from glob import glob

from setuptools import Extension, find_packages, setup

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
    # The generated kernels of the packaged robot in C (rrp3_description/_ckernels.c,
    # made by `python -m rrp3_description.codegen --c-module`); without FMA
    # contraction, so that they equal the generated Python bit for bit.
    ext_modules=[Extension(f'{PACKAGE}._ckernels', [f'{PACKAGE}/_ckernels.c'],
                           extra_compile_args=['-O2', '-ffp-contract=off'])],
    install_requires=['setuptools'],
    zip_safe=False,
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
