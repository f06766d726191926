"""The arm in motion: an animated GIF of a run, drawn from its series.

What each frame draws comes from the recorded series (the bag's): the link
chain from the measured joint positions through the model's forward
kinematics (`Robot.frames`: base, every DH frame, end-effector; so any number
of joints), the controller's reference (a joint reference as a dashed ghost
arm, a task-space one as a point), the target (the last reference), the
contact force of /ft_sensor/wrench as an arrow at the end-effector, and the
wall plane when the scenario's simulator has one (`wall.*`). Two orthogonal
projections: the top view (x, y) and an elevation (z up) seen along the
horizontal axis that shows the wall edge-on (with no wall: along the axis the
end-effector moves least).

Pure (numpy, matplotlib, Pillow); no rclpy. `arm_frames` computes the data,
`ArmDrawing` draws one frame of it, `write_gif` writes them all.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np

#: Frames of an animation, its rate, its resolution: ~4 s of GIF, ~0.3 MB, ~1 s to render.
FRAMES = 40
FPS = 10.0
DPI = 80
#: The last frame is held this long [s] before the GIF loops.
HOLD_S = 1.0
#: Colours of the shared GIF palette (antialiased lines need some greys).
COLOURS = 64
AXES = ('x', 'y', 'z')


@dataclass(frozen=True)
class WallPlane:
    """The wall's plane in base_link: a point [m] and the unit normal out of the wall."""

    point: np.ndarray
    normal: np.ndarray


def wall_of(scenario) -> Optional[WallPlane]:
    """The simulator's wall of a scenario (its `wall.*` parameters), or None when disabled."""
    if scenario is None or not scenario.simulator.get('wall.enabled', False):
        return None
    s = scenario.simulator
    n = np.asarray(s['wall.normal'], dtype=float)
    return WallPlane(np.asarray(s['wall.point'], dtype=float), n / np.linalg.norm(n))


@dataclass(frozen=True)
class ArmFrames:
    """What the frames of an animation show, in base_link [m] (F frames, K chain points)."""

    t: np.ndarray                            #: (F,) s: the stamp of each frame's joint state
    chain: np.ndarray                        #: (F, K, 3): base, frame 0..n, end-effector origins
    reference_chain: Optional[np.ndarray]    #: (F, K, 3): the joint reference's arm, or None
    reference: Optional[np.ndarray]          #: (F, 3): the reference's end-effector point, or None
    target: Optional[np.ndarray]             #: (3,): the last reference's point, or None
    force: Optional[np.ndarray]              #: (F, 3) N: the environment's force on the end-effector
    wall: Optional[WallPlane]


def _at(t: np.ndarray, ts: np.ndarray) -> np.ndarray:
    """Indices of the samples of t in force at the times ts (the last at or before; the first)."""
    return np.clip(np.searchsorted(t, ts, side='right') - 1, 0, len(t) - 1)


def _origins(robot, q: np.ndarray) -> np.ndarray:
    """(N, K, 3): the origins of every frame of `robot.frames` for N joint vectors."""
    return np.stack([T[:, :3, 3] for T in robot.frames(np.atleast_2d(q))], axis=1)


def arm_frames(robot, t, q, *, reference=None, force=None, wall: Optional[WallPlane] = None,
               frames: int = FRAMES, task_axes=None) -> ArmFrames:
    """The data of `frames` frames evenly spaced over the run (the first at the first state).

    t (N,), q (N, n): the joint states. reference: (t_ref, values, space) with
    space 'joint' (values (M, n), joint positions) or 'task' (values (M, k),
    end-effector positions on ``task_axes``, a `spaces.TaskAxes`, default
    x, y, z; an axis the task leaves free is drawn at the measured
    end-effector's), or None. force: (t_f, f (M, 3)) or None."""
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    if len(t) == 0 or q.shape != (len(t), robot.n):
        raise ValueError(f'arm_frames: expected q of shape ({len(t)}, {robot.n}) for '
                         f'{len(t)} stamps, got {q.shape}')
    if frames < 2:
        raise ValueError(f'arm_frames: frames must be at least 2, got {frames}')
    idx = np.unique(_at(t, np.linspace(t[0], t[-1], frames)))
    ts = t[idx]
    ref_chain = ref = target = None
    if reference is not None:
        t_ref, values, space = reference
        values = np.asarray(values, dtype=float)
        at = _at(np.asarray(t_ref, dtype=float), ts)
        if space == 'joint':
            ref_chain = _origins(robot, values[at])
            ref = ref_chain[:, -1]
            target = _origins(robot, values[-1])[0, -1]
        elif space == 'task':
            from .spaces import task_axes as axes_of
            axes = task_axes or axes_of(None, values.shape[1])
            ee = _origins(robot, q[idx])[:, -1]
            ref, target = axes.point(values[at], ee), axes.point(values[-1], ee[-1])[0]
        else:
            raise ValueError(f"arm_frames: reference space must be 'joint' or 'task', got {space!r}")
    f = None
    if force is not None:
        t_f, fv = force
        f = np.asarray(fv, dtype=float)[_at(np.asarray(t_f, dtype=float), ts)]
    return ArmFrames(ts, _origins(robot, q[idx]), ref_chain, ref, target, f, wall)


def _points(a: ArmFrames) -> np.ndarray:
    pts = [a.chain.reshape(-1, 3)]
    if a.reference_chain is not None:
        pts.append(a.reference_chain.reshape(-1, 3))
    if a.reference is not None:
        pts += [a.reference, a.target[None]]
    return np.concatenate(pts)


def views(a: ArmFrames) -> list[tuple[int, int]]:
    """The two projections, as (horizontal, vertical) axis indices: top (x, y), then an
    elevation (h, z) seen along the horizontal axis that shows the wall edge-on, or with no
    wall the axis along which the end-effector moves least."""
    if a.wall is not None:
        along = int(np.argmin(np.abs(a.wall.normal[:2])))
    else:
        along = int(np.argmin(np.ptp(a.chain[:, -1, :2], axis=0)))
    return [(0, 1), (1 - along, 2)]


def _round_up(x: float) -> float:
    """The least of 1, 2, 5 times a power of ten that is at least x > 0."""
    e = 10.0 ** np.floor(np.log10(x))
    return float(next(m * e for m in (1.0, 2.0, 5.0, 10.0) if m * e >= x * (1 - 1e-12)))


def _clip(poly: np.ndarray, n: np.ndarray, c: float) -> np.ndarray:
    """The part of a convex polygon where n . x <= c (Sutherland-Hodgman, one edge)."""
    out = []
    for p, r in zip(poly, np.roll(poly, -1, axis=0)):
        dp, dr = n @ p - c, n @ r - c
        if dp <= 0:
            out.append(p)
        if dp * dr < 0:
            out.append(p + (r - p) * dp / (dp - dr))
    return np.array(out).reshape(-1, 2)


class ArmDrawing:
    """One matplotlib figure of the animation; `show(k)` sets its artists to frame k.

    `arm[v]`, `ghost[v]`, `reference[v]`, `force[v]`: the artists of view v
    (the arm's chain, the reference arm, the reference point, the force arrow)."""

    def __init__(self, a: ArmFrames, title: str = '', dpi: int = DPI) -> None:
        from .figures import _plt
        plt = _plt()
        self.a = a
        self.views = views(a)
        self.fig, axs = plt.subplots(2, 2, figsize=(9.0, 4.4), dpi=dpi, constrained_layout=True,
                                     gridspec_kw={'height_ratios': [1.0, 0.06]})
        self.axes = list(axs[0])
        gs = axs[1, 0].get_gridspec()
        for ax in axs[1]:
            ax.remove()
        legend_ax = self.fig.add_subplot(gs[1, :])    # the legend's row (any matplotlib >= 3.5)
        legend_ax.axis('off')
        self.title = title
        pts = _points(a)
        if a.wall is not None:
            pts = np.concatenate([pts, a.wall.point[None]])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        span = float(max(np.max(hi - lo), 0.2))
        fmax = 0.0 if a.force is None else float(np.max(np.linalg.norm(a.force, axis=1)))
        #: m of arrow per N: 0.1 m stands for a round force near the one that makes the
        #: largest force a quarter of the largest span.
        self.force_per_decimetre = _round_up(0.1 * fmax / (0.25 * span)) if fmax > 0 else 0.0
        self.force_scale = 0.1 / self.force_per_decimetre if fmax > 0 else 0.0
        pad = 0.08 * span + self.force_scale * fmax
        self.arm, self.ghost, self.reference, self.force = [], [], [], []
        for ax, (h, v) in zip(self.axes, self.views):
            c = (lo + hi) / 2
            half = span / 2 + pad
            ax.set_xlim(c[h] - half, c[h] + half)
            ax.set_ylim(c[v] - half, c[v] + half)
            ax.set_aspect('equal')
            ax.grid(True, alpha=0.3)
            ax.set_xlabel(f'{AXES[h]} [m]')
            ax.set_ylabel(f'{AXES[v]} [m]')
            ax.set_title('top view' if v == 1 else f'elevation, seen along {AXES[3 - h - v]}',
                         fontsize=10)
            if a.wall is not None:
                self._wall(ax, h, v)
            ax.plot([0.0], [0.0], 's', color='0.3', ms=7, label='base')
            if a.target is not None:
                ax.plot([a.target[h]], [a.target[v]], '*', color='tab:green', ms=13,
                        label='target')
            # The moving artists are `animated`: drawn over a saved background (blitting),
            # so a frame costs milliseconds, not a whole figure's layout and draw.
            self.ghost.append(ax.plot([], [], '--', color='tab:green', lw=1.2, alpha=0.8,
                                      label='reference arm', animated=True)[0]
                              if a.reference_chain is not None else None)
            self.reference.append(ax.plot([], [], 'x', color='tab:green', ms=9, mew=2,
                                          label='reference', animated=True)[0]
                                  if a.reference is not None else None)
            self.arm.append(ax.plot([], [], '-o', color='tab:blue', lw=3, ms=5, mfc='white',
                                    label='arm', animated=True)[0])
            self.force.append(ax.quiver([0.0], [0.0], [0.0], [0.0], color='tab:red',
                                        angles='xy', scale_units='xy', scale=1.0, width=0.012,
                                        zorder=5, animated=True) if fmax > 0 else None)
        handles, labels = self.axes[0].get_legend_handles_labels()
        if fmax > 0:
            from matplotlib.lines import Line2D
            handles.append(Line2D([], [], color='tab:red', lw=3))
            labels.append(f'contact force (0.1 m: {self.force_per_decimetre:g} N)')
        legend_ax.legend(handles, labels, loc='center', ncol=len(labels), fontsize=8,
                         frameon=False)
        self.fig.suptitle(title, fontsize=11)
        self.text = self.fig.text(0.99, 0.99, '', ha='right', va='top', fontsize=9,
                                  animated=True)
        self.fig.canvas.draw()
        self.fig.set_layout_engine('none')          # frozen: the background is drawn once
        self._background = self.fig.canvas.copy_from_bbox(self.fig.bbox)

    def _wall(self, ax, h: int, v: int) -> None:
        """The wall's section in this view (its trace through the wall's point), the wall side shaded."""
        n, p = self.a.wall.normal, self.a.wall.point
        n2 = np.array([n[h], n[v]])
        if np.linalg.norm(n2) < 1e-9:                 # seen face-on: no trace
            return
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        box = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
        c = float(n2 @ np.array([p[h], p[v]]))
        behind = _clip(box, n2, c)
        if len(behind):
            ax.fill(behind[:, 0], behind[:, 1], color='0.6', alpha=0.35, lw=0, label='wall')
        d = np.array([-n2[1], n2[0]]) * 4 * (x1 - x0)
        m = np.array([p[h], p[v]])
        ax.plot([m[0] - d[0], m[0] + d[0]], [m[1] - d[1], m[1] + d[1]], color='0.35', lw=1.5)
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)

    def show(self, k: int) -> None:
        a = self.a
        for i, (h, v) in enumerate(self.views):
            self.arm[i].set_data(a.chain[k, :, h], a.chain[k, :, v])
            if self.ghost[i] is not None:
                self.ghost[i].set_data(a.reference_chain[k, :, h], a.reference_chain[k, :, v])
            if self.reference[i] is not None:
                self.reference[i].set_data([a.reference[k, h]], [a.reference[k, v]])
            if self.force[i] is not None:
                ee, f = a.chain[k, -1], a.force[k] * self.force_scale
                self.force[i].set_offsets([[ee[h], ee[v]]])
                self.force[i].set_UVC([f[h]], [f[v]])
        line = f't = {a.t[k] - a.t[0]:.2f} s'
        if self.force_scale > 0:                      # the run touched something
            line += f'\n|f| = {np.linalg.norm(a.force[k]):.1f} N'
        self.text.set_text(line)

    def rgb(self) -> np.ndarray:
        """The frame shown: (H, W, 3) uint8 (the background, then the moving artists)."""
        canvas = self.fig.canvas
        canvas.restore_region(self._background)
        for ax, *artists in zip(self.axes, self.ghost, self.reference, self.arm, self.force):
            for artist in artists:
                if artist is not None:
                    ax.draw_artist(artist)
        self.fig.draw_artist(self.text)
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()

    def close(self) -> None:
        from .figures import _plt
        _plt().close(self.fig)


def write_gif(path: Path, a: ArmFrames, title: str = '', fps: float = FPS, dpi: int = DPI) -> Path:
    """Every frame of `a` into an animated GIF (looping; one shared palette)."""
    from PIL import Image
    drawing = ArmDrawing(a, title, dpi)
    try:
        rgbs = []
        for k in range(len(a.t)):
            drawing.show(k)
            rgbs.append(drawing.rgb())
    finally:
        drawing.close()
    sample = Image.fromarray(np.concatenate(rgbs[::max(1, len(rgbs) // 8)] + [rgbs[-1]]))
    palette = sample.quantize(COLOURS, method=Image.Quantize.FASTOCTREE)
    images = [Image.fromarray(x).quantize(palette=palette, dither=Image.Dither.NONE)
              for x in rgbs]
    ms = int(round(1000.0 / fps))
    images[0].save(path, save_all=True, append_images=images[1:], loop=0, optimize=False,
                   duration=[ms] * (len(images) - 1) + [ms + int(HOLD_S * 1000)])
    return Path(path)


def animate(path: Path, title: str, robot, t, q, *, reference=None, force=None,
            wall: Optional[WallPlane] = None, frames: int = FRAMES, task_axes=None) -> Path:
    """`arm_frames` of a run, written by `write_gif` to path."""
    return write_gif(path, arm_frames(robot, t, q, reference=reference, force=force, wall=wall,
                                      frames=frames, task_axes=task_axes), title)
