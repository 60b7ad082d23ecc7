"""A picture of a closed-loop episode: map, global path, driven trajectory, walkers."""


import numpy as np

from npfield_ros1.geometry import rectangle_polygon, transform_points
from npfield_ros1.plotting import save_figure


def render_episode(grid, result, walkers, footprint, out, title=""):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    h, w = grid.shape
    ext = (grid.origin[0], grid.origin[0] + w * grid.resolution, grid.origin[1], grid.origin[1] + h * grid.resolution)
    fig, ax = plt.subplots(figsize=(10, 10 * h / max(w, 1) + 1))
    ax.imshow(np.where(grid.data >= 50, 0.0, np.where(grid.data < 0, 0.5, 1.0)), cmap="gray", vmin=0, vmax=1,
              origin="lower", extent=ext)
    tr = result.trajectory
    if len(tr):
        ax.plot(tr[:, 1], tr[:, 2], "b-", lw=1.5, label="robot")
        for row in tr[:: max(1, len(tr) // 12)]:
            ax.add_patch(Polygon(transform_points(np.asarray(footprint), row[1:4]), closed=True, fill=False, ec="b", lw=0.6))
        for o in walkers:
            for row in tr[:: max(1, len(tr) // 12)]:
                t = row[0]
                ax.add_patch(Polygon(transform_points(rectangle_polygon(o.length, o.width), o.pose_at(t)), closed=True,
                                     fill=False, ec="r", lw=0.6))
    ax.set_title(title or result.message)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if len(tr):
        ax.legend(loc="upper right")
    return save_figure(fig, out, dpi=80)
