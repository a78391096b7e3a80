#!/usr/bin/env python3
"""Plots of an `alma plan` run (thesis figs. 3.2, 3.9): normal force, gap, slack, object states, contact schedule.

usage: plot_plan.py OUT_DIR OBJECT_IDS(comma separated)
Reads OUT_DIR/contacts.csv and OUT_DIR/trajectories.csv, writes OUT_DIR/*.png.
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    header, data = rows[0], rows[1:]
    cols = {name: [float(r[i]) for r in data] for i, name in enumerate(header)}
    return cols


def main():
    out = sys.argv[1]
    objects = [o for o in sys.argv[2].split(",") if o] if len(sys.argv) > 2 else []
    contacts = read(os.path.join(out, "contacts.csv"))
    traj = read(os.path.join(out, "trajectories.csv"))
    t = contacts["t"]
    pairs = [name[: -len("_normal_force")] for name in contacts if name.endswith("_normal_force")]

    fig, ax = plt.subplots(3, 1, sharex=True, figsize=(8, 7))
    for p in pairs:
        ax[0].plot(t, contacts[p + "_normal_force"], label=p)
        ax[1].plot(t, contacts[p + "_gap"], label=p)
        ax[2].plot(t, contacts[p + "_slack1"], label=p + " p1")
        ax[2].plot(t, contacts[p + "_slack2"], "--", label=p + " p2")
    ax[0].set_ylabel("normal force λ [N]")
    ax[1].set_ylabel("gap φ [m]")
    ax[2].set_ylabel("slack p")
    ax[2].set_xlabel("time [s]")
    for a in ax:
        a.grid(True)
        a.legend(fontsize=7)
    fig.suptitle("contact force, gap distance and slack (2.11)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "contact.png"), dpi=110)

    fig, ax = plt.subplots(len(objects) or 1, 1, sharex=True, figsize=(8, 2.6 * max(1, len(objects))), squeeze=False)
    for i, obj in enumerate(objects):
        k = 0
        while f"{obj}_q{k}" in traj:
            ax[i][0].plot(traj["t"], traj[f"{obj}_q{k}"], label=f"{obj} q{k}")
            k += 1
        ax[i][0].set_ylabel(obj)
        ax[i][0].grid(True)
        ax[i][0].legend(fontsize=7)
    ax[-1][0].set_xlabel("time [s]")
    fig.suptitle("object state (angle [rad] or position [m])")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "objects.png"), dpi=110)

    fig, ax = plt.subplots(figsize=(8, 0.6 + 0.45 * max(1, len(pairs))))
    for i, p in enumerate(pairs):
        on = [1 if f > 1.0 else 0 for f in contacts[p + "_normal_force"]]
        ax.fill_between(t, i + 0.1, [i + 0.1 + 0.8 * o for o in on], step="post")
    ax.set_yticks([i + 0.5 for i in range(len(pairs))])
    ax.set_yticklabels(pairs, fontsize=7)
    ax.set_xlabel("time [s]")
    ax.set_title("contact schedule chosen by the planner (λ > 1 N)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "contact_schedule.png"), dpi=110)


if __name__ == "__main__":
    main()
