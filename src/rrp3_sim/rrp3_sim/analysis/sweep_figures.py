"""PNG figures of a sweep, from its results.csv rows.

- 2-D grid (two grid keys with several values): a heatmap per chosen metric
  (the mean over the random samples of each cell), beside its prediction and
  the difference when the figure names a theory column; and stability.png,
  each cell's worst status (ok, saturated, diverged, failed).
- 1-D grid: each metric against the swept value (the prediction as a dashed
  line); with random keys, against each random key, one series per grid value.
- Random keys only: each metric against each random key.
Runs that are not ok are marked. More than two varying grid keys: no figures.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..sweepfile import cell_value
from .figures import _plt

DEFAULT_METRICS = ('error.final_norm', 'error.rms_norm')
#: Stability classes, worst last: (name, colour).
CLASSES = (('ok', '#4caf50'), ('saturated', '#ff9800'), ('diverged', '#e53935'),
           ('failed', '#9e9e9e'))


def _num(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return float('nan')


def _figures(sweep, rows):
    from ..sweepfile import Figure
    if sweep.figures:
        return list(sweep.figures)
    present = {k for r in rows for k in r}
    return [Figure(m) for m in DEFAULT_METRICS if m in present]


def _cls(row) -> int:
    if row['status'] == 'ok':
        return 1 if row.get('saturated') else 0
    return 2 if row['status'] == 'diverged' else 3


def _label(f) -> str:
    return f.label or f.metric


def _values(row, col) -> float:
    return _num(row.get(col)) if row['status'] == 'ok' else float('nan')


def sweep_figures(sweep, rows: list[dict], fig_dir: Path) -> list[Path]:
    """Write the sweep's figures into fig_dir; their paths."""
    if not rows:
        return []
    dims = sweep.varying
    figs = _figures(sweep, rows)
    fig_dir.mkdir(parents=True, exist_ok=True)
    if len(dims) == 2:
        return [_heatmap(fig_dir, sweep, rows, dims, f) for f in figs] + \
            [_stability(fig_dir, sweep, rows, dims)]
    if len(dims) > 2:
        return []
    x_keys = list(sweep.random) or dims
    return [_curves(fig_dir, sweep, rows, dims, x_keys, f) for f in figs]


def _cells(sweep, rows, dims, fn):
    """A (len(dims[0]), len(dims[1])) array of fn(rows of that cell)."""
    a, b = (sweep.grid[d] for d in dims)
    out = np.full((len(a), len(b)), np.nan)
    for i, va in enumerate(a):
        for j, vb in enumerate(b):
            cell = [r for r in rows
                    if r[dims[0]] == cell_value(va) and r[dims[1]] == cell_value(vb)]
            if cell:
                out[i, j] = fn(cell)
    return out


def _mean(col):
    def fn(cell):
        v = np.array([_values(r, col) for r in cell])
        return float(np.mean(v[np.isfinite(v)])) if np.any(np.isfinite(v)) else np.nan
    return fn


def _grid_axes(ax, sweep, dims):
    a, b = (sweep.grid[d] for d in dims)
    ax.set_xticks(range(len(b)), [f'{v:g}' if isinstance(v, float) else str(v) for v in b])
    ax.set_yticks(range(len(a)), [f'{v:g}' if isinstance(v, float) else str(v) for v in a])
    ax.set_xlabel(dims[1])
    ax.set_ylabel(dims[0])


def _annotate(ax, z, fmt='{:.4g}'):
    for (i, j), v in np.ndenumerate(z):
        ax.text(j, i, '-' if not np.isfinite(v) else fmt.format(v), ha='center', va='center',
                fontsize=8, color='k', bbox=dict(boxstyle='round,pad=0.15', fc='w', alpha=0.6, lw=0))


def _heatmap(fig_dir, sweep, rows, dims, f) -> Path:
    plt = _plt()
    panels = [(_label(f), _cells(sweep, rows, dims, _mean(f.metric)))]
    if f.theory:
        theory = _cells(sweep, rows, dims, _mean(f.theory))
        panels += [(f'theory: {f.theory}', theory), ('measured - theory', panels[0][1] - theory)]
    fig, axs = plt.subplots(1, len(panels), figsize=(4.6 * len(panels) + 0.6, 4.2),
                            constrained_layout=True, squeeze=False)
    fig.suptitle(f'{sweep.base.name}: {_label(f)}'
                 + (f' (mean of {sweep.samples} samples per cell)' if sweep.samples > 1 else ''))
    scale = [np.nanmin(panels[0][1]) if np.any(np.isfinite(panels[0][1])) else 0.0,
             np.nanmax(panels[0][1]) if np.any(np.isfinite(panels[0][1])) else 1.0]
    for k, (ax, (title, z)) in enumerate(zip(axs[0], panels)):
        kw = {} if k == 2 else {'vmin': scale[0], 'vmax': scale[1]}
        im = ax.imshow(z, origin='lower', aspect='auto', cmap='coolwarm' if k == 2 else 'viridis',
                       **kw)
        fig.colorbar(im, ax=ax, shrink=0.85)
        _annotate(ax, z, '{:.2e}' if k == 2 else '{:.4g}')
        _grid_axes(ax, sweep, dims)
        ax.set_title(title, fontsize=9)
    path = fig_dir / f'heatmap_{f.metric}.png'
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _stability(fig_dir, sweep, rows, dims) -> Path:
    plt = _plt()
    from matplotlib.colors import BoundaryNorm, ListedColormap
    worst = _cells(sweep, rows, dims, lambda cell: max(_cls(r) for r in cell))
    counts = _cells(sweep, rows, dims, lambda cell: sum(_cls(r) > 0 for r in cell))
    fig, ax = plt.subplots(figsize=(6.2, 4.6), constrained_layout=True)
    cmap = ListedColormap([c for _, c in CLASSES])
    ax.imshow(worst, origin='lower', aspect='auto', cmap=cmap,
              norm=BoundaryNorm(np.arange(len(CLASSES) + 1) - 0.5, len(CLASSES)))
    if sweep.samples > 1:
        _annotate(ax, counts, '{:.0f} not ok')
    _grid_axes(ax, sweep, dims)
    from matplotlib.patches import Patch
    ax.legend(handles=[Patch(color=c, label=n) for n, c in CLASSES], loc='upper left',
              bbox_to_anchor=(1.01, 1.0), fontsize=8)
    ax.set_title(f'{sweep.base.name}: stability map (worst run of each cell)', fontsize=10)
    path = fig_dir / 'stability.png'
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def _xy(rows, key):
    vals = [r[key] for r in rows]
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
        return np.array(vals, dtype=float), None
    names = list(dict.fromkeys(map(str, vals)))
    return np.array([names.index(str(v)) for v in vals], dtype=float), names


def _curves(fig_dir, sweep, rows, dims, x_keys, f) -> Path:
    plt = _plt()
    fig, axs = plt.subplots(1, len(x_keys), figsize=(6.4 * len(x_keys), 4.4),
                            constrained_layout=True, squeeze=False)
    fig.suptitle(f'{sweep.base.name}: {_label(f)}')
    groups = ([(None, rows)] if not (sweep.random and dims) else
              [(v, [r for r in rows if r[dims[0]] == cell_value(v)]) for v in sweep.grid[dims[0]]])
    for ax, key in zip(axs[0], x_keys):
        for gv, grp in groups:
            if not grp:
                continue
            x, names = _xy(grp, key)
            y = np.array([_values(r, f.metric) for r in grp])
            order = np.argsort(x, kind='stable')
            label = 'measured' if gv is None else f'{dims[0]} = {gv}'
            style = 'o' if sweep.random else 'o-'
            ax.plot(x[order], y[order], style, ms=4, label=label)
            if f.theory:
                yt = np.array([_values(r, f.theory) for r in grp])
                ax.plot(x[order], yt[order], '--', label='theory' if gv is None else
                        f'theory, {gv}')
            bad = np.array([_cls(r) for r in grp])
            for c, (name, colour) in enumerate(CLASSES[1:], start=1):
                sel = bad == c
                if np.any(sel):
                    ax.plot(x[sel], np.where(np.isfinite(y[sel]), y[sel], np.nanmin(y)
                                             if np.any(np.isfinite(y)) else 0.0), 'x',
                            color=colour, ms=8, mew=2, label=f'{name} ({int(sel.sum())})')
            if names:
                ax.set_xticks(range(len(names)), names)
        ax.set_xlabel(key)
        ax.set_ylabel(_label(f))
        ax.grid(True, alpha=0.3)
        ax.legend(loc='best', fontsize=8)
    path = fig_dir / f'{f.metric}.png'
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
