"""PNG figures of a run, like the report's: joints, errors, efforts, forces."""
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


def _grid(plt, title: str, n: int = 3):
    fig, axs = plt.subplots(n, 1, sharex=True, figsize=(8, 2.2 * n + 0.6), constrained_layout=True)
    fig.suptitle(title)
    return fig, axs


def joints(path: Path, title: str, t, q, ref=None) -> Path:
    """q(t); ref: optional (t_ref, q_ref) of the reference."""
    plt = _plt()
    fig, axs = _grid(plt, f'{title}: joint positions')
    for i, ax in enumerate(axs):
        ax.plot(t, q[:, i], label='measured')
        if ref is not None:
            ax.plot(ref[0], ref[1][:, i], '--', label='reference')
        ax.set_ylabel(JOINT_LABELS[i])
        ax.grid(True, alpha=0.3)
        ax.legend(loc='best', fontsize=8)
    axs[-1].set_xlabel('time [s]')
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def errors(path: Path, title: str, t, e, task: bool) -> Path:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 3.6), constrained_layout=True)
    labels = [f'e_{a} [m]' for a in AXES] if task else ['e_q1 [rad]', 'e_q2 [m]', 'e_q3 [rad]']
    for i in range(e.shape[1]):
        ax.plot(t, e[:, i], label=labels[i])
    ax.axhline(0.0, color='k', lw=0.5)
    ax.set_title(f'{title}: {"task-space" if task else "joint"} error (reference - measured)')
    ax.set_xlabel('time [s]')
    ax.set_ylabel('error [m]' if task else 'error [rad | m]')
    ax.grid(True, alpha=0.3)
    ax.legend(loc='best', fontsize=8)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def efforts(path: Path, title: str, t, u, limits) -> Path:
    plt = _plt()
    fig, axs = _grid(plt, f'{title}: applied joint efforts')
    for i, ax in enumerate(axs):
        ax.plot(t, u[:, i], label='applied')
        for s in (-1, 1):
            ax.axhline(s * limits[i], color='r', ls=':', lw=0.8,
                       label='effort limit' if s > 0 else None)
        ax.set_ylabel(EFFORT_LABELS[i])
        ax.grid(True, alpha=0.3)
        ax.legend(loc='best', fontsize=8)
    axs[-1].set_xlabel('time [s]')
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def forces(path: Path, title: str, t, f, t_d=None, f_d=None) -> Path:
    plt = _plt()
    fig, axs = _grid(plt, f'{title}: contact force on the end-effector (base frame)')
    for i, ax in enumerate(axs):
        ax.plot(t, f[:, i], label='measured /ft_sensor/wrench')
        if f_d is not None:
            ax.plot(t_d, f_d[:, i], '--', label='desired')
        ax.set_ylabel(f'f_{AXES[i]} [N]')
        ax.grid(True, alpha=0.3)
        ax.legend(loc='best', fontsize=8)
    axs[-1].set_xlabel('time [s]')
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def task(path: Path, title: str, t, x, x_ref=None) -> Path:
    plt = _plt()
    fig, axs = _grid(plt, f'{title}: end-effector position (base frame)')
    for i, ax in enumerate(axs):
        ax.plot(t, x[:, i], label='measured')
        if x_ref is not None:
            ax.plot(t, x_ref[:, i], '--', label='reference')
        ax.set_ylabel(f'{AXES[i]} [m]')
        ax.grid(True, alpha=0.3)
        ax.legend(loc='best', fontsize=8)
    axs[-1].set_xlabel('time [s]')
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
