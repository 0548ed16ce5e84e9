#!/usr/bin/env python3
"""Renders the NASA Blunt Fin (PLOT3D, density) from three sides with one volflow.Renderer and
shows them with matplotlib.

    PYTHONPATH=build/ci/python python3 examples/orbit_with_matplotlib.py [--save out.png]

The data is read from ../shared/data/real/bluntfin (relative to the repository root); the set-up
(topology, spatial index) is done once and reused for every camera.
"""
import argparse
import math
import pathlib

import matplotlib
import numpy as np

import volflow

ROOT = pathlib.Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data" / "real" / "bluntfin" / "bluntfinxyz.bin"


def turned(camera, degrees):
    """The camera turned about its view-up (z here) through the focal point."""
    focal = np.array(camera["focal_point"])
    x, y, z = np.array(camera["position"]) - focal
    a = math.radians(degrees)
    position = focal + [x * math.cos(a) - y * math.sin(a), x * math.sin(a) + y * math.cos(a), z]
    return dict(camera, position=position.tolist())


def over_black(image):
    """A premultiplied RGBA image composited over black, for display: its colour channels."""
    return np.clip(image[..., :3], 0.0, 1.0)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--save", help="write the figure to this file instead of showing it")
    args = parser.parse_args()
    if args.save:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    mesh = volflow.read(DATA, field="density")
    lo, hi = (float(f(mesh.fields["density"])) for f in (np.min, np.max))
    renderer = volflow.Renderer(
        mesh, size=(320, 240),
        # Faint where the flow is free, dense in the compressed air in front of the fin.
        transfer_function={"preset": "Inferno (matplotlib)",
                           "opacity": [[lo, 0.0], [1.0, 0.02], [2.0, 0.3], [hi, 1.0]]})
    # Look from above and to the side, z up, as the fin stands on the plate.
    (x0, y0, z0), (x1, y1, z1) = renderer.bounds
    focal = [(x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2]
    radius = math.dist((x0, y0, z0), (x1, y1, z1)) / 2
    base = dict(renderer.camera, focal_point=focal, view_up=[0, 0, 1],
                position=[focal[0] - 1.6 * radius, focal[1] - 1.9 * radius, focal[2] + 1.2 * radius])

    figure, axes = plt.subplots(1, 3, figsize=(9.6, 2.6), dpi=100)
    for ax, degrees in zip(axes, (0, 60, 120)):
        ax.imshow(over_black(renderer.render(turned(base, degrees))))
        ax.set_title(f"azimuth {degrees}°", fontsize=9)
        ax.axis("off")
    figure.suptitle(f"Blunt Fin density, {mesh.tets.shape[0]:,} tets ({renderer.method})",
                    fontsize=10)
    figure.tight_layout()
    if args.save:
        figure.savefig(args.save)
    else:
        plt.show()


if __name__ == "__main__":
    main()
