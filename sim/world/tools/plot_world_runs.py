#!/usr/bin/python3
"""Figures of the standard world runs from world_trace CSVs (use Debian's /usr/bin/python3).

  world_trace track scenes/tracks/fssim_FSG.yaml track_fsg.csv
  world_trace lap scenes/tracks/fssim_FSG.yaml lap_fsg.csv
  world_trace accel accel.csv ; world_trace spin spin.csv
  plot_world_runs.py DIR      (reads those four files in DIR, writes PNGs there)
"""
import csv
import math
import os
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt


def load(path):
    rows = list(csv.DictReader(open(path)))
    return {k: [float(r[k]) if k != "kind" else r[k] for r in rows] for k in rows[0]}


def main(d):
    track = list(csv.DictReader(open(os.path.join(d, "track_fsg.csv"))))
    lap = load(os.path.join(d, "lap_fsg.csv"))
    fig, ax = plt.subplots(1, 2, figsize=(15, 6))
    colours = {"blue": "b", "yellow": "gold", "orange": "orange", "big_orange": "r"}
    for kind, c in colours.items():
        pts = [(float(r["x"]), float(r["y"])) for r in track if r["kind"] == kind]
        if pts:
            ax[0].scatter(*zip(*pts), c=c, s=10, label=kind + " cones")
    centre = [(float(r["x"]), float(r["y"])) for r in track if r["kind"] == "centre"]
    ax[0].plot(*zip(*centre), "k--", lw=0.8, label="centreline")
    sc = ax[0].scatter(lap["x"], lap["y"], c=lap["speed"], s=2, cmap="viridis")
    fig.colorbar(sc, ax=ax[0], label="speed (m/s)")
    ax[0].axis("equal")
    ax[0].set_title("FSG lap (rear-axle path coloured by speed)")
    ax[0].legend(loc="lower right", fontsize=7)
    ax[1].plot(lap["t"], lap["lat_err"], label="lateral offset from centreline (m)")
    ax[1].plot(lap["t"], lap["speed"], label="speed (m/s)")
    ax[1].plot(lap["t"], lap["target"], ":", label="target speed (m/s)")
    ax[1].set_xlabel("t (s)")
    ax[1].legend()
    ax[1].grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "world_lap_fsg.png"), dpi=90)

    for name in ("accel", "spin"):
        r = load(os.path.join(d, name + ".csv"))
        fig, ax = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
        ax[0].plot(r["t"], r["speed"], label="speed (m/s)")
        ax[0].plot(r["t"], [abs(w) * 180 / math.pi / 10 for w in r["yaw_rate"]],
                   label="|yaw rate| (deg/s / 10)")
        ax[0].axhline(20, ls=":", c="k")
        ax[0].axhline(50, ls=":", c="r")
        ax[0].legend()
        amag = [math.sqrt(a * a + b * b + c * c) for a, b, c in zip(r["ax"], r["ay"], r["az"])]
        ax[1].plot(r["t"], amag, label="|a_world_imu| (m/s^2)")
        ax[1].plot(r["t"], r["sfz"], label="specific force z, IMU frame (m/s^2)")
        ax[1].legend()
        ax[2].plot(r["t"], [x * 180 / math.pi for x in r["roll"]], label="roll (deg)")
        ax[2].plot(r["t"], [x * 180 / math.pi for x in r["pitch"]], label="pitch (deg)")
        for k in ("fz0", "fz2"):
            ax[2].plot(r["t"], [f / 100 for f in r[k]], label=k + " (N / 100)")
        ax[2].legend()
        ax[2].set_xlabel("t (s)")
        for a in ax:
            a.grid(alpha=0.3)
        fig.suptitle(name)
        fig.tight_layout()
        fig.savefig(os.path.join(d, "world_%s.png" % name), dpi=90)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else ".")
