#!/usr/bin/python3
"""Plots of an `alma scenario run` output directory (series.csv): object coordinates (truth and open-loop
estimate, thesis fig. 3.13), manipulation contact forces (fig. 3.2), base position. Debian's python3-matplotlib."""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(directory):
    with open(os.path.join(directory, "series.csv")) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        print("no samples")
        return 1
    cols = rows[0].keys()
    t = [float(r["t"]) for r in rows]

    def col(name):
        return [float(r[name]) if r[name] not in ("nan", "") else float("nan") for r in rows]

    objects = sorted({c[: -len("_true")] for c in cols if c.endswith("_true")})
    if objects:
        fig, ax = plt.subplots(len(objects), 1, figsize=(7, 2.6 * len(objects)), squeeze=False)
        for a, o in zip(ax[:, 0], objects):
            a.plot(t, col(o + "_true"), label="truth (Bullet)")
            a.plot(t, col(o + "_est"), "--", label="open-loop estimate")
            a.set_ylabel(o)
            a.grid(True)
            a.legend()
        ax[-1, 0].set_xlabel("t [s]")
        fig.tight_layout()
        fig.savefig(os.path.join(directory, "objects.png"), dpi=110)
    forces = [c for c in cols if c.endswith("_force") and any(float(r[c]) > 1.0 for r in rows)]
    fig, a = plt.subplots(figsize=(7, 2.8))
    for c in forces:
        a.plot(t, col(c), label=c[: -len("_force")])
    a.set_xlabel("t [s]")
    a.set_ylabel("contact force [N]")
    a.grid(True)
    if forces:
        a.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(directory, "contact_forces.png"), dpi=110)
    fig, a = plt.subplots(figsize=(7, 2.8))
    for c in ("base_x", "base_y", "base_z"):
        a.plot(t, col(c), label=c)
    a.set_xlabel("t [s]")
    a.set_ylabel("[m]")
    a.grid(True)
    a.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(directory, "base.png"), dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
