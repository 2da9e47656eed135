#!/usr/bin/python3
"""Plots of a sweep folder: each key metric against each parameter, failures marked.

    /usr/bin/python3 scripts/sweep/plot_sweep.py SWEEP_DIR

Reads SWEEP_DIR/sweep.csv and SWEEP_DIR/sweep.json (both written by `limo sweep`) and writes
SWEEP_DIR/plot_<parameter>.png: one panel per key metric, every run a dot (green: passes the
sweep's criterion, red: fails; a red cross on the top edge: no value), the median over runs
per value as a line, the criterion's bounds dashed, the first failing value dotted.
Exit 2 on bad input, naming the file and line.
"""
import csv
import json
import math
import os
import statistics
import sys


class SweepDataError(Exception):
    pass


def safe_name(s):
    return "".join(c if (c.isalnum() or c in ".+-_") else "-" for c in s)


def as_float(s):
    try:
        v = float(s)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def read_inputs(sweep_dir):
    meta_path = os.path.join(sweep_dir, "sweep.json")
    csv_path = os.path.join(sweep_dir, "sweep.csv")
    for p in (meta_path, csv_path):
        if not os.path.isfile(p):
            raise SweepDataError(f"{p}: file not found")
    try:
        with open(meta_path) as f:
            meta = json.load(f)
    except json.JSONDecodeError as e:
        raise SweepDataError(f"{meta_path}:{e.lineno}: {e.msg}")
    with open(csv_path, newline="") as f:
        reader = csv.DictReader(f)
        header = reader.fieldnames or []
        for col in ["run", "pass"] + ["param:" + p["name"] for p in meta["parameters"]]:
            if col not in header:
                raise SweepDataError(f"{csv_path}:1: missing column '{col}'")
        rows = []
        for lineno, row in enumerate(reader, start=2):
            if None in row or any(v is None for v in row.values()):
                raise SweepDataError(f"{csv_path}:{lineno}: wrong number of fields")
            if row["pass"] not in ("0", "1"):
                raise SweepDataError(f"{csv_path}:{lineno}: column 'pass': '{row['pass']}'")
            rows.append(row)
    return meta, rows


def plot_parameter(plt, sweep_dir, meta, param, rows):
    col = "param:" + param["name"]
    values = [v["text"] for v in param["values"]]
    numeric = all(as_float(v) is not None for v in values)
    log_x = bool(param.get("log_axis")) and numeric and all(as_float(v) > 0 for v in values)
    if numeric:
        pos = {v: as_float(v) for v in values}
    else:
        pos = {v: i for i, v in enumerate(values)}
    metrics = meta["key_metrics"]
    bounds = {b["metric"]: b for b in meta.get("bounds", [])}
    ncol = min(3, len(metrics))
    nrow = (len(metrics) + ncol - 1) // ncol
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.6 * ncol, 3.5 * nrow), squeeze=False)
    first = param.get("first_failing")
    for k, metric in enumerate(metrics):
        ax = axes[k // ncol][k % ncol]
        have = [r for r in rows if r[col] in pos]
        finite = [as_float(r.get(metric)) for r in have]
        finite = [y for y in finite if y is not None]
        positive = bool(finite) and min(finite) > 0
        log_y = positive and max(finite) / min(finite) > 100
        top = max(finite) if finite else 1.0
        for ok, colour in ((True, "#2e7d32"), (False, "#c62828")):
            xs, ys, xm = [], [], []
            for r in have:
                if (r["pass"] == "1") != ok:
                    continue
                y = as_float(r.get(metric))
                if y is None:
                    xm.append(pos[r[col]])
                else:
                    xs.append(pos[r[col]])
                    ys.append(y)
            ax.scatter(xs, ys, s=22, c=colour, zorder=3, label="pass" if ok else "fail")
            if xm:
                ax.scatter(xm, [top] * len(xm), marker="x", s=40, c=colour, zorder=3,
                           label="no value" if not ok else None)
        mx, my = [], []
        for v in values:
            ys = [as_float(r.get(metric)) for r in have if r[col] == v]
            ys = [y for y in ys if y is not None]
            if ys:
                mx.append(pos[v])
                my.append(statistics.median(ys))
        ax.plot(mx, my, color="#555", lw=1.2, zorder=2, label="median")
        b = bounds.get(metric)
        if b:
            for lim in (b.get("max"), b.get("min")):
                if lim is not None:
                    ax.axhline(lim, color="#c62828", ls="--", lw=1, zorder=1)
        if first is not None and first in pos:
            ax.axvline(pos[first], color="#c62828", ls=":", lw=1.2, zorder=1)
        if param.get("nominal") is not None and numeric:
            ax.axvline(param["nominal"], color="#1565c0", ls=":", lw=1, zorder=1)
        if log_x:
            ax.set_xscale("log")
        if log_y:
            ax.set_yscale("log")
        if not numeric:
            ax.set_xticks(range(len(values)))
            ax.set_xticklabels(values, rotation=30)
        ax.set_xlabel(param["name"])
        ax.set_title(metric, fontsize=10)
        ax.grid(alpha=0.3)
        if k == 0:
            ax.legend(fontsize=7)
    for k in range(len(metrics), nrow * ncol):
        axes[k // ncol][k % ncol].axis("off")
    title = f"{meta['name']}: {param['name']}"
    if first is not None:
        title += f" (first failing value {first}, red dotted)"
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    out = os.path.join(sweep_dir, "plot_" + safe_name(param["name"]) + ".png")
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    try:
        meta, rows = read_inputs(argv[1])
    except SweepDataError as e:
        print(f"plot_sweep.py: {e}", file=sys.stderr)
        return 2
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    for param in meta["parameters"]:
        print(plot_parameter(plt, argv[1], meta, param, rows))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
