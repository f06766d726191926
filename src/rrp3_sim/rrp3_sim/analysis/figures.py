"""PNG figures of a run, like the report's: joints, errors, efforts, forces.

Any number of joints and task components: the labels come from the caller
(spaces.py: the robot's joint names and units, the law's task axes); the
defaults are the report arm's."""
from __future__ import annotations

from pathlib import Path

import numpy as np

JOINT_LABELS = ('q1 [rad]', 'q2 [m]', 'q3 [rad]')
EFFORT_LABELS = ('tau1 [N m]', 'f2 [N]', 'tau3 [N m]')
AXES = ('x', 'y', 'z')


def _plt():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def _panels(path: Path, title: str, t, y, ylabels, label: str, ref=None,
            ref_label: str = 'reference', limits=None) -> Path:
    """Stacked panels, one per component of y (N, n), with optional reference
    (t_ref, y_ref) and symmetric limits per component; a component past the
    labels given is labelled by its index."""
    plt = _plt()
    n = y.shape[1]
    ylabels = [ylabels[i] if i < len(ylabels) else f'{label} {i + 1}' for i in range(n)]
    fig, axs = plt.subplots(n, 1, sharex=True, figsize=(8, 2.4 * n), constrained_layout=True,
                            squeeze=False)
    fig.suptitle(title)
    for i, ax in enumerate(axs[:, 0]):
        ax.plot(t, y[:, i], label=label)
        if ref is not None:
            ax.plot(ref[0], ref[1][:, i], '--', label=ref_label)
        if limits is not None:
            for s in (-1, 1):
                ax.axhline(s * limits[i], color='r', ls=':', lw=0.8,
                           label='effort limit' if s > 0 else None)
        ax.set_ylabel(ylabels[i])
        ax.grid(True, alpha=0.3)
        ax.legend(loc='best', fontsize=8)
    axs[-1, 0].set_xlabel('time [s]')
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def joints(path: Path, title: str, t, q, ref=None, labels=JOINT_LABELS) -> Path:
    """q(t); ref: optional (t_ref, q_ref) of the reference; labels: one per joint."""
    return _panels(path, f'{title}: joint positions', t, q, labels, 'measured', ref)


def efforts(path: Path, title: str, t, u, limits, labels=EFFORT_LABELS) -> Path:
    return _panels(path, f'{title}: applied joint efforts', t, u, labels, 'applied',
                   limits=limits)


def forces(path: Path, title: str, t, f, t_d=None, f_d=None) -> Path:
    return _panels(path, f'{title}: contact force on the end-effector (base frame)', t, f,
                   [f'f_{a} [N]' for a in AXES], 'measured /ft_sensor/wrench',
                   None if f_d is None else (t_d, f_d), 'desired')


def task(path: Path, title: str, t, x, x_ref=None, labels=None) -> Path:
    """The task-space state x (N, k); labels: one per component (default x, y, z [m])."""
    return _panels(path, f'{title}: end-effector position (base frame)', t, x,
                   labels or [f'{a} [m]' for a in AXES], 'measured',
                   None if x_ref is None else (t, x_ref))


def errors(path: Path, title: str, t, e, task: bool, labels=None, unit: str = '') -> Path:
    """e (N, k) in one panel; labels: one per component (default: the report arm's);
    unit: the y axis's (default m for a task, 'rad or m' for joints)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 3.6), constrained_layout=True)
    if labels is None:
        labels = [f'e_{a} [m]' for a in AXES] if task else ['e_q1 [rad]', 'e_q2 [m]', 'e_q3 [rad]']
    labels = list(labels)[:e.shape[1]]
    labels += [f'e_{i + 1}' for i in range(len(labels), e.shape[1])]
    for i in range(e.shape[1]):
        ax.plot(t, e[:, i], label=labels[i])
    ax.axhline(0.0, color='k', lw=0.5)
    ax.set_title(f'{title}: {"task-space" if task else "joint"} error (reference - measured)')
    ax.set_xlabel('time [s]')
    ax.set_ylabel(f'error [{unit or ("m" if task else "rad or m")}]')
    ax.grid(True, alpha=0.3)
    ax.legend(loc='best', fontsize=8)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def parameter_estimate(path: Path, title: str, t, estimate, true=None) -> Path:
    """The adaptive law's estimate pi^(t) - pi^(0), one panel per link (its ten
    inertial parameters); true: the plant's pi - pi^(0), dashed, when known."""
    from rrp3_description.regressor import PARAMETER_NAMES, PARAMETERS_PER_LINK
    plt = _plt()
    links = estimate.shape[1] // PARAMETERS_PER_LINK
    fig, axs = plt.subplots(links, 1, sharex=True, figsize=(8, 2.6 * links),
                            constrained_layout=True)
    fig.suptitle(f'{title}: parameter estimate, change from the controller\'s model')
    change = estimate - estimate[0]
    for i, ax in enumerate(np.atleast_1d(axs)):
        for j, name in enumerate(PARAMETER_NAMES):
            k = i * PARAMETERS_PER_LINK + j
            line, = ax.plot(t, change[:, k], label=name)
            if true is not None and abs(true[k]) > 1e-12:
                ax.axhline(true[k], color=line.get_color(), ls='--', lw=0.8)
        ax.set_ylabel(f'link {i + 1} [kg, kg m, kg m²]')
        ax.grid(True, alpha=0.3)
        ax.legend(loc='upper left', fontsize=7, ncol=5)
    np.atleast_1d(axs)[-1].set_xlabel('time [s] (dashed: the plant\'s true change)')
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
