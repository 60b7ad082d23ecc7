"""A picture of one sub-map: occupancy, footprint, obstacle track, potentials over the horizon."""


import numpy as np

from npfield_ros1.dataset.errors import DatasetError
from npfield_ros1.dataset.store import PotentialDataset
from npfield_ros1.geometry import rectangle_polygon, transform_points
from npfield_ros1.plotting import save_figure


def show(data_dir, out, submap: int = 0, footprint: int = 0, direction: int = 0):
    """Render sub-map ``submap`` to the PNG ``out``.

    Panels: the sub-map with the obstacle at k = 0..H and the footprint at a free pose;
    the stored labels (mean over each cell's headings) for the static frame and for
    steps 1 and H of ``direction``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    ds = PotentialDataset(data_dir)
    if not 0 <= submap < len(ds):
        raise DatasetError("--submap %d out of range [0, %d)" % (submap, len(ds)))
    names = list(ds.footprints)
    if not 0 <= footprint < len(names):
        raise DatasetError("--footprint %d out of range [0, %d)" % (footprint, len(names)))
    hz = ds.config["obstacle"]["horizon"]
    nd = ds.config["obstacle"]["headings"]
    if not 0 <= direction < nd:
        raise DatasetError("--direction %d out of range [0, %d)" % (direction, nd))
    s, res = ds.size, ds.resolution
    ext = (0, s * res, 0, s * res)
    grid = ds.get("submaps", submap)
    labels = ds.labels(submap)[:, footprint].mean(axis=-1).reshape(-1, s, s)  # (V, S, S)
    obs = ds.get("obstacles", submap)[direction]  # (H+1, 4): x, y, heading, speed
    ob = ds.config["obstacle"]
    rect = rectangle_polygon(ob["length"], ob["width"])
    poly = np.asarray(ds.footprints[names[footprint]])
    # The footprint drawn at a low-potential cell near the centre, heading 0.
    idx = np.arange(s * s)
    centre_dist = np.hypot(idx % s - s / 2, idx // s - s / 2) / s
    best = int(np.argmin(labels[0].ravel() + 0.2 * centre_dist))
    robot = ((best % s + 0.5) * res, (best // s + 0.5) * res, 0.0)

    fig, axes = plt.subplots(1, 4, figsize=(17, 4.4))
    occ_img = np.where(grid < 0, 0.5, np.where(grid >= 50, 0.0, 1.0))
    axes[0].imshow(occ_img, cmap="gray", vmin=0, vmax=1, origin="lower", extent=ext)
    axes[0].set_title("sub-map %d, footprint %s, walker %.2f m/s" % (submap, names[footprint], obs[0, 3]))
    panels = [(0, "static frame"), (1 + direction * hz, "step k=1"), (direction * hz + hz, "step k=%d" % hz)]
    for ax, (v, title) in zip(axes[1:], panels):
        im = ax.imshow(labels[v], cmap="inferno", vmin=0, vmax=1, origin="lower", extent=ext)
        ax.set_title("potential, %s" % title)
    fig.colorbar(im, ax=axes[1:], fraction=0.02)
    cmap = plt.get_cmap("viridis")
    for ax in axes:
        for k in range(hz + 1):
            ax.add_patch(Polygon(transform_points(rect, obs[k, :3]), closed=True, fill=False, lw=1, ec=cmap(k / hz)))
        ax.plot(obs[:, 0], obs[:, 1], "c.-", lw=0.8, ms=2)
        ax.add_patch(Polygon(transform_points(poly, robot), closed=True, fill=False, lw=1.5, ec="lime"))
        ax.set_xlim(0, s * res)
        ax.set_ylim(0, s * res)
        ax.set_xlabel("x [m]")
    axes[0].set_ylabel("y [m]")
    return save_figure(fig, out, dpi=90)
