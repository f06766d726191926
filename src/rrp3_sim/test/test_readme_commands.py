"""Every command of the README's shell blocks, as written.

Each line is taken apart the way the shell would (shlex) and checked against
the real thing: `make` targets exist in the Makefile; the suite's executables
(bare, under `ros2 run PKG`, or as `install/PKG/lib/PKG/EXE`) belong to the
package named and accept the arguments (node parameters go through the
nodes' own validation, scenarios resolve and load); `ros2 launch` arguments
are the launch file's; pinned `pip install` versions are requirements/'s.
The cheap ones run for real (`experiment --list`, every `--help`); the
experiment itself runs in the integration tests and in CI (.ci/run runs the
colcon block's commands). What needs a real ROS install or Docker (colcon
build in a ROS workspace, rosdep, docker) is only recognised, never ignored
silently: an unknown command fails the test.
"""
import re
import shlex
import subprocess
from pathlib import Path

import pytest
import yaml
from launchcheck import declared_arguments

from rrp3_sim.experiment import parser as experiment_parser
from rrp3_sim.processes import EXECUTABLE_PACKAGES, executable
from rrp3_sim.scenario import ScenarioError, find_scenario, load_scenario

ROOT = Path(__file__).resolve().parents[3]
README = (ROOT / 'README.md').read_text()
#: Commands a real ROS 2 install, Docker or a shell provides (checked by hand).
EXTERNAL = {'cd', 'source', 'git', 'rosdep', 'docker', 'wait', 'kill'}


def commands() -> list[list[str]]:
    """Every command of every ```bash block: && chains and & split, comments dropped."""
    out = []
    for block in re.findall(r'```bash\n(.*?)```', README, re.S):
        for line in block.splitlines():
            words = shlex.split(line, comments=True)
            cmd = []
            for w in words + ['&&']:
                if w in ('&&', '&'):
                    if cmd:
                        out.append(cmd)
                    cmd = []
                else:
                    cmd.append(w)
    return out


def ros_params(argv: list[str]) -> dict:
    """-p name:=value pairs after --ros-args, values parsed as ROS 2 parses them (YAML);
    remaps (-r from:=to, e.g. -r __ns:=/arm1) are taken apart and left out."""
    assert argv[:1] == ['--ros-args'], argv
    out, it = {}, iter(argv[1:])
    for w in it:
        assert w in ('-p', '-r'), f'unexpected {w!r} in {argv}'
        name, value = next(it).split(':=', 1)
        if w == '-r':
            assert name and value, argv
            continue
        out[name] = yaml.safe_load(value)
    return out


def check_node_parameters(exe: str, params: dict, tmp_path: Path) -> None:
    """Through the nodes' own validation, as a scenario's sections (the
    parameters a scenario leaves to the runner, through the node's settings)."""
    from rrp3_sim.scenario import RUNNER_OWNED
    owned = {k: params.pop(k) for k in list(params) if k in RUNNER_OWNED}
    if exe == 'simulator':
        from rrp3_sim.settings import simulator_settings
        simulator_settings(owned)
    elif owned:
        from rrp3_controllers.settings import PUBLISHED
        from rrp3_ros.gate import parse_expected_subscribers
        assert set(owned) == {'expected_subscribers'}, owned
        parse_expected_subscribers('expected_subscribers', owned['expected_subscribers'], PUBLISHED)
    doc = {'duration': 1.0, 'controller': {'controller': 'joint_pd_gravity'}, 'simulator': {}}
    section = doc['controller'] if exe == 'controller' else doc['simulator']
    section.update({k: v for k, v in params.items() if k != 'mode'})
    if exe == 'simulator' and 'mode' in params:
        assert params['mode'] in ('realtime', 'lockstep'), params
    f = tmp_path / 'cmd.yaml'
    f.write_text(yaml.safe_dump(doc))
    load_scenario(f)            # ScenarioError with the reason if a value is wrong


def suite_command(cmd: list[str]):
    """(package or None, executable, arguments) of a command running one of ours."""
    if cmd[:2] == ['ros2', 'run']:
        return cmd[2], cmd[3], cmd[4:]
    m = re.fullmatch(r'install/(\w+)/lib/(\w+)/([\w-]+)', cmd[0])
    if m:
        assert m.group(1) == m.group(2), cmd
        return m.group(1), m.group(3), cmd[1:]
    if cmd[0] in EXECUTABLE_PACKAGES:
        return None, cmd[0], cmd[1:]
    return None


def makefile_targets() -> set:
    return set(re.findall(r'^([\w-]+):', (ROOT / 'Makefile').read_text(), re.M))


def pinned() -> dict:
    pins = {}
    for f in ('runtime.txt', 'constraints.txt'):
        for line in (ROOT / 'requirements' / f).read_text().splitlines():
            m = re.match(r'([\w.-]+)==([\w.]+)', line)
            if m:
                pins[m.group(1).lower().replace('_', '-')] = m.group(2)
    return pins


def test_the_readme_has_the_commands_this_test_knows():
    cmds = commands()
    assert len(cmds) > 25
    words = {c[0] for c in cmds}
    assert {'make', 'experiment', 'analyze', 'controller', 'simulator', 'ros2'} <= words


def check_sweep_command(args: list[str]) -> None:
    """A sweep command: its options are the sweep's; a shipped sweep it names loads
    (a placeholder like my_sweep.yaml stands for the user's own file)."""
    from rrp3_sim.sweep import shipped_sweeps
    from rrp3_sim.sweepfile import load_sweep
    r = subprocess.run([executable('sweep'), *(args if args == ['--list'] else ['--help'])],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
    if args == ['--list']:
        assert 'force_p_kf_stiffness' in r.stdout, r.stdout
        return
    for a in args:
        if a.startswith('--'):
            assert a in r.stdout, f'sweep has no option {a}'
    shipped = {p.stem: p for p in shipped_sweeps()}
    if args[0] in shipped:
        load_sweep(shipped[args[0]])
    else:
        assert args[0].endswith('.yaml'), args


@pytest.mark.parametrize('cmd', commands(), ids=lambda c: ' '.join(c)[:60])
def test_readme_command(cmd, tmp_path):
    ours = suite_command(cmd)
    if ours is not None:
        package, exe, args = ours
        assert exe in EXECUTABLE_PACKAGES, f'{exe}: not one of the suite\'s executables'
        if package is not None:
            assert EXECUTABLE_PACKAGES[exe] == package, f'{exe} is in {EXECUTABLE_PACKAGES[exe]}'
        if exe in ('controller', 'simulator'):
            check_node_parameters(exe, ros_params(args), tmp_path)
        elif exe == 'experiment':
            ns = experiment_parser().parse_args(args)          # SystemExit on a bad option
            if ns.list:
                r = subprocess.run([executable('experiment'), *args], capture_output=True,
                                   text=True, timeout=60)
                assert r.returncode == 0 and 'joint_pd_gravity' in r.stdout, r.stdout + r.stderr
            else:
                try:
                    load_scenario(find_scenario(ns.scenario))
                except ScenarioError as e:
                    pytest.fail(f'{" ".join(cmd)}: {e}')
        elif exe == 'viewer':
            from rrp3_sim.settings import viewer_settings
            viewer_settings(ros_params(args))
        elif exe == 'recorder':
            from rrp3_sim.settings import recorder_settings
            recorder_settings(ros_params(args))
        elif exe == 'analyze':
            from rrp3_sim.analysis.cli import parser as analyze_parser
            analyze_parser().parse_args(args)                   # SystemExit on a bad option
        elif exe == 'sweep':
            check_sweep_command(args)
        return
    if cmd[0] == 'make':
        assert cmd[1] in makefile_targets(), cmd
    elif cmd[:2] == ['ros2', 'launch']:
        path = ROOT / 'src' / cmd[2] / 'launch' / cmd[3]
        declared = declared_arguments(path)
        for a in cmd[4:]:
            name, value = a.split(':=', 1)
            assert name in declared, f'{cmd[3]} has no argument {name}'
    elif cmd[:2] == ['pip', 'install']:
        pins = pinned()
        for req in cmd[2:]:
            name, version = req.split('==')
            assert pins.get(name.lower().replace('_', '-')) == version, (req, 'requirements/ pins '
                                                                       f'{pins.get(name.lower())}')
    elif cmd[:2] == ['colcon', 'build']:
        assert len(cmd) == 2           # a real ROS 2 workspace: plain colcon build
    else:
        assert cmd[0] in EXTERNAL, f'unknown command in the README: {" ".join(cmd)}'


@pytest.mark.parametrize('exe', sorted(EXECUTABLE_PACKAGES))
def test_every_executable_answers_help(exe):
    r = subprocess.run([executable(exe), '--help'], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and 'usage' in r.stdout.lower(), r.stdout + r.stderr


@pytest.mark.parametrize('exe, variant', [('simulator', None), ('recorder', None), ('viewer', None),
                                          ('controller', None), ('controller', 'adaptive')])
def test_every_node_prints_its_defaults_as_a_params_file(exe, variant):
    """`NODE --print-params [LAW]`: a params file of the node's defaults, from its schema."""
    import yaml

    from rrp3_description.resources import flatten
    from rrp3_sim import settings as sim
    r = subprocess.run([executable(exe), '--print-params', *([variant] if variant else [])],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
    values = flatten(yaml.safe_load(r.stdout)['/**']['ros__parameters'])
    if exe == 'controller':           # the common parameters and the law's, with its gains
        from rrp3_controllers import settings as ctl
        law = variant or ctl.schema().defaults()['controller']
        expected = ctl.defaults(law)
        assert values['controller'] == law and 'kd' in values
    else:
        expected = getattr(sim, f'{exe}_schema')().defaults()
    assert values == expected
