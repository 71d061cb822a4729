"""Top-down plot of a populated room: obstacles, seats, start points, paths, outcomes (matplotlib, PNG)."""
from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from scenesit.atomic import atomic_path
from scenesit.populate.freespace import FreeSpace
from scenesit.populate.seating import front_point
from scenesit.schema import Seat

_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
            "#bcbd22", "#17becf")


@dataclass(frozen=True)
class PlotPerson:
    """One person on the plot (world frame xy, metres).

    Attributes:
        label: e.g. "h0".
        start: (3,) x, y, yaw (radians).
        waypoints: (k, 2) the planned path after the start.
        track: (T, 2) the pelvis's path as simulated.
        seat: the seat's index in the seats list.
        success: seated by the success rule.
    """

    label: str
    start: np.ndarray
    waypoints: np.ndarray
    track: np.ndarray
    seat: int
    success: bool


def plot_room(space: FreeSpace, seats: Sequence[Seat], people: Sequence[PlotPerson], out: str | os.PathLike, *,
              title: str = "", dpi: int = 110) -> None:
    """Write the top-down PNG to ``out`` (atomically).

    Grey: obstacles on the floor (walls, furniture footprints); light grey: where a walking
    person's body does not fit (clearance below ``body_radius``). Each seat is an arrow along
    its forward direction with its id, its front point a small cross; each person a coloured
    start marker (triangle pointing along its yaw), its planned path dashed, its simulated
    pelvis track solid, and a ring on its seat: filled when seated, hollow when not.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lo, hi = space.extent()
    fig, ax = plt.subplots(figsize=(6.4, 6.4 * (hi[1] - lo[1]) / max(hi[0] - lo[0], 1e-6) * 0.9 + 0.6))
    tight = np.where(space.occupied, 2.0, np.where(space.clearance < space.params.body_radius, 1.0, 0.0))
    ax.imshow(tight.T, origin="lower", extent=(lo[0], hi[0], lo[1], hi[1]), cmap="Greys", vmin=0, vmax=2.6,
              interpolation="nearest")
    for seat in seats:
        c, f = seat.center, seat.forward
        ax.arrow(c[0], c[1], 0.25 * f[0], 0.25 * f[1], width=0.03, color="#2e8b57", length_includes_head=True)
        ax.annotate(f"s{seat.id}", (c[0], c[1]), xytext=(-4, -10), textcoords="offset points", fontsize=8,
                    color="#2e8b57")
        fp = front_point(seat)
        ax.plot(fp[0], fp[1], "x", color="#2e8b57", ms=5)
    for k, person in enumerate(people):
        col = _COLOURS[k % len(_COLOURS)]
        x, y, yaw = person.start
        ax.plot(x, y, marker=(3, 0, np.degrees(yaw) - 90), color=col, ms=11, ls="none")
        path = np.vstack([[x, y], np.asarray(person.waypoints).reshape(-1, 2)])
        ax.plot(path[:, 0], path[:, 1], "--", color=col, lw=1.2)
        if len(person.track):
            ax.plot(person.track[:, 0], person.track[:, 1], "-", color=col, lw=2.0)
        seat = seats[person.seat]
        ax.plot(seat.center[0], seat.center[1], "o", ms=13, mec=col, mew=2,
                mfc=col if person.success else "none")
        ax.annotate(person.label, (x, y), xytext=(6, 4), textcoords="offset points", fontsize=8, color=col)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or "top-down: seats (green), paths (dashed), tracks (solid), filled ring = seated",
                 fontsize=9)
    fig.tight_layout()
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    plt.close(fig)
