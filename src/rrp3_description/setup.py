"""ament_python package rrp3_description (colcon build, or pip install)."""
import os
import sys
from concurrent.futures import ThreadPoolExecutor
from glob import glob

from setuptools import Distribution, find_packages, setup
from setuptools.command.build_ext import build_ext

PACKAGE = 'rrp3_description'
HERE = os.path.dirname(os.path.abspath(__file__))


def _source_package():
    """This source tree's rrp3_description (not an installed one): the generators."""
    sys.path.insert(0, HERE)
    try:
        import rrp3_description.ckernels
        import rrp3_description.urdf
        from rrp3_description.model import Model
        from rrp3_description.params import load_params
    finally:
        sys.path.remove(HERE)
    params = load_params(os.path.join(HERE, 'config', 'robot.yaml'))
    return rrp3_description, params, Model.from_params(params)


def shipped_robots():
    """(file, Model) of every shipped robot but the packaged one: config/*.yaml
    besides robot.yaml, and urdf/*.urdf besides the generated rrp3.urdf (the
    packaged robot again). Taken from the files present; loaded as published
    (check_inertia=False: the classic Puma's tensors; loading them at run time
    still checks them unless told not to)."""
    pkg, _, _ = _source_package()
    from rrp3_description.errors import RobotDescriptionError
    from rrp3_description.model import Model
    from rrp3_description.params import load_params
    from rrp3_description.urdf_loader import load_urdf_params
    files = [(p, load_params) for p in sorted(glob(os.path.join(HERE, 'config', '*.yaml')))
             if os.path.basename(p) != 'robot.yaml']
    files += [(p, load_urdf_params) for p in sorted(glob(os.path.join(HERE, 'urdf', '*.urdf')))
              if os.path.basename(p) != 'rrp3.urdf']
    out = []
    for path, load in files:
        try:
            out.append((path, Model.from_params(load(path, check_inertia=False))))
        except RobotDescriptionError as e:      # e.g. a URDF whose chain needs a tip_link: built at first use
            print(f'[rrp3_description] no shipped C kernels for {os.path.relpath(path, HERE)}: {e}')
    return out


def generate_urdf():
    """urdf/rrp3.urdf from config/robot.yaml (generated at every build, never
    committed), before setup() lists the data files."""
    pkg, params, _ = _source_package()
    text = pkg.urdf.generate_urdf(params)
    path = os.path.join(HERE, 'urdf', 'rrp3.urdf')
    os.makedirs(os.path.dirname(path), exist_ok=True)
    old = open(path).read() if os.path.exists(path) else None
    if old != text:
        with open(path, 'w') as f:
            f.write(text)


class KernelsBuildExt(build_ext):
    """Builds the shipped robots' C kernels: rrp3_description._ckernels, the
    packaged robot's, generated from config/robot.yaml's traced model and
    compiled by ckernels.compile_module, the function that builds any model's
    kernels into the cache at run time; and, for every other shipped robot
    (shipped_robots()), _shipped/_k_<key>, which the installed package finds by
    the model's key (ckernels.build_shipped: a copy of the kernel cache's
    module of that key, built there first if missing). Two at a time. Nothing
    generated is committed: a changed robot file is simply built again."""

    def run(self):
        pkg, _, model = _source_package()
        ck = pkg.ckernels
        out = os.path.join(HERE if self.inplace else self.build_lib, PACKAGE)
        shipped = os.path.join(out, ck.SHIPPED_DIR)
        with ThreadPoolExecutor(max_workers=2) as pool:
            jobs = [pool.submit(ck.compile_module, model, ck.SHIPPED, out, label='the packaged robot.yaml')]
            jobs += [pool.submit(ck.build_shipped, m, shipped, label=os.path.relpath(path, HERE))
                     for path, m in shipped_robots()]
            self._outputs = [str(j.result()) for j in jobs]
        for path in self._outputs:
            print(f'[rrp3_description] built shipped C kernels: {path}')

    def get_outputs(self):
        return list(getattr(self, '_outputs', []))

    def get_source_files(self):
        return []


class BinaryDistribution(Distribution):
    """A platform package: it ships a compiled module (built by KernelsBuildExt)."""

    def has_ext_modules(self):
        return True


generate_urdf()
setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    # The C runtime of the generated kernels: compiled with them by setup.py,
    # and at run time for another model (rrp3_description.ckernels).
    package_data={PACKAGE: ['csrc/*.c', 'csrc/*.h']},
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml', 'README.md']),
        (f'share/{PACKAGE}/config', glob('config/*.yaml')),
        (f'share/{PACKAGE}/urdf', glob('urdf/*.urdf')),
    ],
    cmdclass={'build_ext': KernelsBuildExt},
    distclass=BinaryDistribution,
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
