#!/usr/bin/python3
"""Self-contained HTML reports (inline CSS, images beside the page, no network).

    /usr/bin/python3 scripts/report/report.py RUN_DIR            # RUN_DIR/report.html
    /usr/bin/python3 scripts/report/report.py --summary RESULTS   # RESULTS/summary.html
    /usr/bin/python3 scripts/report/report.py --sweep SWEEP_DIR   # SWEEP_DIR/report.html
    /usr/bin/python3 scripts/report/report.py --compare CMP_DIR   # CMP_DIR/report.html

A run report makes the plots first (plots.py), then lists: scenario, pass/fail with the
failing criteria, the metrics table, the renders the C++ side wrote (top.png, chase_*.png,
map.png, cones.png) and the plots.  The summary page has one row per run folder under
RESULTS (pass/fail, key metrics, top-view thumbnail, link to its report); run reports that
do not exist yet are built.  Exit status: 0 written, 2 bad input (message names the
file); --summary exits 1 when some run folder could not be read (shown as ERROR rows).
The comparison page (compare_report.py) shows a `limo compare` folder's tables and plots.
"""

import csv
import html
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import compare_report  # noqa: E402
import plots  # noqa: E402
import runio  # noqa: E402

CSS = """
body { font-family: -apple-system, 'Segoe UI', Helvetica, Arial, sans-serif; margin: 2em auto;
       max-width: 1300px; color: #222; padding: 0 1em; }
h1 { margin-bottom: 0.2em; } h2 { border-bottom: 1px solid #ddd; padding-bottom: 0.2em; }
.verdict { display: inline-block; padding: 0.3em 0.9em; border-radius: 4px; color: white;
           font-weight: bold; font-size: 1.2em; }
.pass { background: #2e7d32; } .fail { background: #c62828; } .error { background: #6d4c41; }
.none { background: #616161; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.7em; text-align: left; font-size: 0.92em; }
th { background: #f3f3f3; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
tr.failrow td { background: #fdecea; }
figure { display: inline-block; margin: 0.5em; vertical-align: top; }
figure img { max-width: 100%; border: 1px solid #ccc; }
figcaption { font-size: 0.85em; color: #555; }
.failures li { color: #c62828; } .muted { color: #777; }
"""

RUN_KEY_METRICS = [
    ("error", "ate_rmse_m", "ATE RMSE [m]"),
    ("error", "seed_relative_pct", "relative err [%]"),
    ("error", "max_pos_err_m", "max pos err [m]"),
    ("gt", "peak_speed_mps", "peak speed [m/s]"),
    ("gt", "peak_yaw_rate_dps", "peak yaw rate [deg/s]"),
    ("timing", "update_ms_p99", "update p99 [ms]"),
    ("timing", "core_realtime_factor", "core RT factor"),
]


def esc(x):
    return html.escape(str(x), quote=True)


def fmt(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, (list, tuple)):
        return ", ".join(fmt(x) for x in v)
    return str(v)


def page(title, body):
    return (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{esc(title)}</title><style>{CSS}</style></head>\n<body>\n{body}\n"
            f"</body></html>\n")


def verdict(ok):
    """ok: True, False, or None (metrics.json "pass": null: the scenario has no criteria)."""
    if ok is None:
        return '<span class="verdict none">ran (no criteria)</span>'
    return f'<span class="verdict {"pass" if ok else "fail"}">{"PASS" if ok else "FAIL"}</span>'


def metrics_table(metrics):
    rows = []
    skip = {"scenario", "pass", "criteria", "failures"}
    for key, value in metrics.items():
        if key in skip:
            continue
        if isinstance(value, dict):
            for sub, v in value.items():
                rows.append((key, sub, v))
        else:
            rows.append(("", key, value))
    cells = "\n".join(
        f"<tr><td>{esc(g)}</td><td>{esc(k)}</td><td class=\"num\">{esc(fmt(v))}</td></tr>"
        for g, k, v in rows)
    return f"<table><tr><th>group</th><th>metric</th><th>value</th></tr>\n{cells}</table>"


def figures(names, captions=None):
    captions = captions or {}
    return "\n".join(
        f'<figure><img src="{esc(n)}" alt="{esc(n)}"><figcaption>{esc(captions.get(n, n))}'
        f"</figcaption></figure>" for n in names)


RENDER_CAPTIONS = {
    "top.png": "Top view: ground-truth and estimated trajectories",
    "map.png": "Map points coloured by distance to the true surface",
    "cones.png": "Cone close-up: map points on the cones",
    "cone_scan.png": "The same close-up: one LiDAR revolution near the cone, mixed pixels "
                     "(returns merging two surfaces) red, the others blue",
}


def build_run_report(run_dir):
    """Writes RUN_DIR/report.html (and the plots); returns its path."""
    metrics = runio.read_metrics(run_dir)
    for tum in ("gt.tum", "est.tum"):
        runio.read_tum(os.path.join(run_dir, tum))  # malformed trajectories fail the report
    plot_names = plots.make_plots(run_dir)
    renders = runio.render_files(run_dir)
    failures = metrics.get("failures", [])
    body = [f"<h1>{esc(metrics['scenario'])}</h1>",
            f"<p>{verdict(metrics['pass'])} &nbsp; seed {esc(metrics.get('seed', '?'))}, "
            f"{esc(fmt(metrics.get('sim_duration_s', '?')))} s simulated, "
            f"{esc(fmt(metrics.get('distance_m', '?')))} m driven</p>"]
    if failures:
        body.append("<h2>Failing criteria</h2><ul class=\"failures\">" +
                    "".join(f"<li>{esc(f)}</li>" for f in failures) + "</ul>")
    body.append("<h2>Metrics</h2>" + metrics_table(metrics))
    body.append("<h2>Renders</h2>")
    captions = dict(RENDER_CAPTIONS)
    captions.update({n: f"Chase camera, frame {n[6:-4]}" for n in renders
                     if n.startswith(runio.RENDER_GLOB_PREFIX)})
    body.append(figures(renders, captions) if renders else
                '<p class="muted">No renders in this run folder.</p>')
    body.append("<h2>Plots</h2>" + figures(plot_names))
    files = [n for n in ("gt.tum", "est.tum", "map.ply", "map_fused.ply", "cones.csv",
                         "cones.yaml", "cones_gt.csv", "run.log", "metrics.json",
                         "timeseries.csv", "updates.csv", "road.csv", "imu.csv")
             if os.path.isfile(os.path.join(run_dir, n))]
    body.append("<h2>Files</h2><p>" +
                " &middot; ".join(f'<a href="{esc(n)}">{esc(n)}</a>' for n in files) + "</p>")
    out = os.path.join(run_dir, "report.html")
    with open(out, "w") as f:
        f.write(page(f"{metrics['scenario']} - limo-velo-sim", "\n".join(body)))
    return out


def _metric(metrics, group, key):
    v = metrics.get(group, {}).get(key) if isinstance(metrics.get(group), dict) else None
    return fmt(v) if v is not None else "-"


def build_summary(results_dir):
    """Writes RESULTS/summary.html; returns (path, number of runs that could not be read)."""
    if not os.path.isdir(results_dir):
        raise runio.RunDataError(f"{results_dir}: not a directory")
    runs = sorted(d for d in os.listdir(results_dir)
                  if os.path.isfile(os.path.join(results_dir, d, "metrics.json")))
    rows, bad, passed, unjudged = [], 0, 0, 0
    head = "".join(f"<th>{esc(label)}</th>" for _, _, label in RUN_KEY_METRICS)
    for name in runs:
        run_dir = os.path.join(results_dir, name)
        try:
            metrics = runio.read_metrics(run_dir)
            if not os.path.isfile(os.path.join(run_dir, "report.html")):
                build_run_report(run_dir)
        except runio.RunDataError as e:
            bad += 1
            rows.append(f'<tr class="failrow"><td>{esc(name)}</td>'
                        f'<td><span class="verdict error">ERROR</span></td>'
                        f'<td colspan="{len(RUN_KEY_METRICS) + 1}">{esc(e)}</td></tr>')
            continue
        passed += metrics["pass"] is True
        unjudged += metrics["pass"] is None
        thumb = (f'<a href="{esc(name)}/report.html"><img src="{esc(name)}/top.png" '
                 f'alt="top view" width="220"></a>'
                 if os.path.isfile(os.path.join(run_dir, "top.png")) else "-")
        cells = "".join(f'<td class="num">{esc(_metric(metrics, g, k))}</td>'
                        for g, k, _ in RUN_KEY_METRICS)
        rows.append(f'<tr class="{"failrow" if metrics["pass"] is False else ""}">'
                    f'<td><a href="{esc(name)}/report.html">{esc(metrics["scenario"])}</a></td>'
                    f"<td>{verdict(metrics['pass'])}</td>{cells}<td>{thumb}</td></tr>")
    body = (f"<h1>Scenario suite</h1><p>{passed} of {len(runs)} runs pass"
            f"{f', {unjudged} ran without criteria' if unjudged else ''}"
            f"{f', {bad} unreadable' if bad else ''}.</p>"
            f"<table><tr><th>scenario</th><th>verdict</th>{head}<th>top view</th></tr>\n"
            + "\n".join(rows) + "</table>")
    out = os.path.join(results_dir, "summary.html")
    with open(out, "w") as f:
        f.write(page("limo-velo-sim results", body))
    return out, bad


def read_sweep(path):
    """sweep.csv: columns 'run', 'pass', 'param:<key.path>'..., then metric columns."""
    if not os.path.isfile(path):
        raise runio.RunDataError(f"{path}: file not found")
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        header = reader.fieldnames or []
        for col in ("run", "pass"):
            if col not in header:
                raise runio.RunDataError(f"{path}:1: missing column '{col}'")
        params = [c for c in header if c.startswith("param:")]
        if not params:
            raise runio.RunDataError(f"{path}:1: no 'param:<key>' column")
        rows = []
        for lineno, row in enumerate(reader, start=2):
            if None in row or any(v is None for v in row.values()):
                raise runio.RunDataError(f"{path}:{lineno}: wrong number of fields")
            if row["pass"].strip().lower() not in ("0", "1", "true", "false"):
                raise runio.RunDataError(f"{path}:{lineno}: column 'pass': '{row['pass']}'")
            rows.append(row)
    if not rows:
        raise runio.RunDataError(f"{path}: no data rows")
    metrics = [c for c in header if c not in ("run", "pass") and c not in params]
    return params, metrics, rows


def _as_float(s):
    try:
        return float(s)
    except ValueError:
        return None


def plot_sweep(sweep_dir, params, metrics, rows):
    plt = plots._pyplot()
    names = []
    ok = [r["pass"].strip().lower() in ("1", "true") for r in rows]
    numeric = [m for m in metrics if all(_as_float(r[m]) is not None for r in rows)][:6]
    for p in params:
        xs = [_as_float(r[p]) for r in rows]
        if any(x is None for x in xs) or not numeric:
            continue
        fig, axes = plt.subplots(1, len(numeric), figsize=(4 * len(numeric), 3.6), squeeze=False)
        for ax, m in zip(axes[0], numeric):
            ys = [_as_float(r[m]) for r in rows]
            order = sorted(range(len(xs)), key=xs.__getitem__)
            ax.plot([xs[i] for i in order], [ys[i] for i in order], color="#999", zorder=1)
            ax.scatter(xs, ys, c=["#2e7d32" if o else "#c62828" for o in ok], zorder=2)
            ax.set_xlabel(p[len("param:"):])
            ax.set_title(m, fontsize=10)
            ax.grid(alpha=0.3)
        fig.suptitle("Sweep (green: pass, red: fail)")
        name = "sweep_" + "".join(ch if ch.isalnum() else "_" for ch in p[6:]) + ".png"
        fig.tight_layout()
        fig.savefig(os.path.join(sweep_dir, name), dpi=plots.DPI)
        plt.close(fig)
        names.append(name)
    return names


def build_sweep_report(sweep_dir):
    params, metrics, rows = read_sweep(os.path.join(sweep_dir, "sweep.csv"))
    plot_names = plot_sweep(sweep_dir, params, metrics, rows)
    cols = params + ["pass"] + metrics
    head = "".join(f"<th>{esc(c[6:] if c.startswith('param:') else c)}</th>" for c in cols)
    body_rows = []
    for r in rows:
        ok = r["pass"].strip().lower() in ("1", "true")
        run = r["run"].strip()
        link = os.path.join(run, "report.html")
        name = (f'<a href="{esc(link)}">{esc(run)}</a>'
                if os.path.isfile(os.path.join(sweep_dir, link)) else esc(run))
        cells = "".join(f'<td class="num">{esc(r[c])}</td>' for c in cols)
        body_rows.append(f'<tr class="{"" if ok else "failrow"}"><td>{name}</td>{cells}</tr>')
    n_pass = sum(r["pass"].strip().lower() in ("1", "true") for r in rows)
    body = (f"<h1>Parameter sweep</h1><p>{n_pass} of {len(rows)} runs pass.</p>"
            f"<table><tr><th>run</th>{head}</tr>\n" + "\n".join(body_rows) + "</table>"
            "<h2>Plots</h2>" + figures(plot_names) +
            '<p><a href="sweep.csv">sweep.csv</a></p>')
    out = os.path.join(sweep_dir, "report.html")
    with open(out, "w") as f:
        f.write(page("limo-velo-sim sweep", body))
    return out


def main(argv):
    args = argv[1:]
    try:
        if len(args) == 2 and args[0] == "--summary":
            out, bad = build_summary(args[1])
            print(out)
            return 1 if bad else 0
        if len(args) == 2 and args[0] == "--sweep":
            print(build_sweep_report(args[1]))
            return 0
        if len(args) == 2 and args[0] == "--compare":
            print(compare_report.build_compare_report(args[1], page, esc, figures))
            return 0
        if len(args) == 1 and not args[0].startswith("-"):
            print(build_run_report(args[0]))
            return 0
    except runio.RunDataError as e:
        print(f"report.py: {e}", file=sys.stderr)
        return 2
    print(__doc__.strip(), file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
