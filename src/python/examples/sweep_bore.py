#!/usr/bin/env python3
"""Sweep the restrictor bore of the paper's configuration 4 from Python.

    python3 sweep_bore.py [problems/fig3-config4.json] [--out bore.png] [-n 16]

Without a scene it takes configuration 4 beside it (an install's
share/morpho/examples/) or from the source tree's problems/.

Loads the scene, simulates it for bores from 0.05 to 2 mm (the span of
Figure S5) and prints the swept area of each; with matplotlib installed it
also draws area against bore into --out.  Each point is one call to
morpho.simulate with the bore set by its scene path.
"""

import argparse
import os
import sys

import numpy as np

import morpho


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    # installed: the scene beside the example (share/morpho/examples); in the source tree: problems/
    default = os.path.join(here, "fig3-config4.json")
    if not os.path.exists(default):
        default = os.path.join(here, "..", "..", "..", "problems", "fig3-config4.json")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene", nargs="?", default=default)
    ap.add_argument("--out", default="sweep-bore.png", help="figure (needs matplotlib)")
    ap.add_argument("-n", type=int, default=16, help="bores (log-spaced)")
    args = ap.parse_args()

    bores = np.geomspace(0.05e-3, 2e-3, args.n)
    areas = []
    for d in bores:
        r = morpho.simulate(args.scene, set={"restrictors[1].diameter": float(d)})
        areas.append(r.metrics["swept_area_m2"])
        print(f"bore {d * 1e3:7.4f} mm: swept area {areas[-1] * 1e6:8.2f} mm^2, {r.cycles} cycles"
              f"{'' if r.converged else ' (not converged)'}")
    areas = np.array(areas)
    best = int(np.argmax(areas))
    print(f"largest: {areas[best] * 1e6:.2f} mm^2 at {bores[best] * 1e3:.4f} mm")

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figure", file=sys.stderr)
        return 0
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.semilogx(bores * 1e3, areas * 1e6, "o-")
    ax.set_xlabel("restrictor bore (mm)")
    ax.set_ylabel("swept area (mm$^2$)")
    ax.set_title("Configuration 4 against the restrictor bore")
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
