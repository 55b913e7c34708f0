"""Draw the simulated hand and object from above (matplotlib), for docs and `plant check --plot`."""

from __future__ import annotations

import numpy as np


def draw_hand(plant, ax, alpha: float = 1.0, show_contacts: bool = True) -> None:
    """Links as thick lines, the object outline, contacts and the POM, in mm (x right, y up)."""
    m, d = plant.model, plant.data
    r_link = plant.cfg.hand.finger.link_radius_mm
    for name in ("A1g", "A2g", "B1g", "B2g"):
        g = m.geom(name).id
        p = d.geom_xpos[g] * 1000
        R = d.geom_xmat[g].reshape(3, 3)
        half = m.geom_size[g][1] * 1000
        a, b = p - R[:, 2] * half, p + R[:, 2] * half
        # draw the capsule as its outline: a rectangle with round ends
        ax.plot([a[0], b[0]], [a[1], b[1]], color="0.35", lw=1.0, alpha=alpha, zorder=2)
        n = (b - a)[:2] / max(np.linalg.norm((b - a)[:2]), 1e-9)
        perp = np.array([-n[1], n[0]]) * r_link
        ax.fill([a[0] + perp[0], b[0] + perp[0], b[0] - perp[0], a[0] - perp[0]],
                [a[1] + perp[1], b[1] + perp[1], b[1] - perp[1], a[1] - perp[1]], color="0.6", alpha=0.5 * alpha, zorder=1)
        for c in (a, b):
            ax.add_patch(_circle(c[:2], r_link, "0.6", 0.5 * alpha))
    body = plant.model.body("object").id
    pos = d.xpos[body][:2] * 1000
    R = d.xmat[body].reshape(3, 3)[:2, :2]
    for outline in plant.obj.outlines():
        pts = outline @ R.T + pos
        ax.fill(pts[:, 0], pts[:, 1], color="tab:orange", alpha=0.35 * alpha, zorder=3)
        ax.plot(np.r_[pts[:, 0], pts[0, 0]], np.r_[pts[:, 1], pts[0, 1]], color="tab:orange", lw=1, alpha=alpha, zorder=3)
    palm = m.geom("palm").id
    pp, ps = d.geom_xpos[palm] * 1000, m.geom_size[palm] * 1000
    ax.fill([pp[0] - ps[0], pp[0] + ps[0], pp[0] + ps[0], pp[0] - ps[0]],
            [pp[1] - ps[1], pp[1] - ps[1], pp[1] + ps[1], pp[1] + ps[1]], color="0.3", alpha=0.6 * alpha)
    if show_contacts:
        for i in range(d.ncon):
            ax.plot(*(d.contact[i].pos[:2] * 1000), "r.", ms=5, alpha=alpha, zorder=5)
    z = plant.true_pom()
    ax.plot(z[0], z[1], "b+", ms=8, alpha=alpha, zorder=6)
    ax.set_aspect("equal")


def _circle(c, r, color, alpha):
    import matplotlib.patches as mpatches
    return mpatches.Circle(c, r, color=color, alpha=alpha, lw=0, zorder=1)
