#!/usr/bin/python3
"""Plots of one run folder as PNGs beside the data (matplotlib, Agg backend).

    /usr/bin/python3 scripts/report/plots.py RUN_DIR

Writes plot_errors.png, plot_profile.png, plot_axes.png (from timeseries.csv),
plot_time_offset.png (when the run estimated the LiDAR-IMU time offset), plot_cone_map.png
(from cones.csv and cones_gt.csv, if present),
plot_latency.png, plot_degeneracy.png (from updates.csv, if present), plot_road.png (from
road.csv, if present) and plot_imu_psd.png (from imu.csv, if present). Exit status 2 with a
message naming the file and line when an input is missing or malformed.
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import runio  # noqa: E402

DPI = 100
plt = None  # matplotlib.pyplot, imported once the inputs have been validated (it is slow)


def _pyplot():
    global plt
    if plt is None:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot
        plt = matplotlib.pyplot
    return plt
GT_COLOR = "#1f77b4"
EST_COLOR = "#d62728"


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return os.path.basename(path)


def _annotate_peak(ax, t, y, label, unit, offset=(10, -14), ha="left"):
    values = [abs(v) for v in y]
    i = max(range(len(values)), key=values.__getitem__)
    ax.plot([t[i]], [y[i]], "o", color="black")
    ax.annotate(f"{label} {values[i]:.3g} {unit} at t={t[i]:.1f} s", (t[i], y[i]),
                textcoords="offset points", xytext=offset, ha=ha, fontsize=9,
                arrowprops=dict(arrowstyle="-", color="#555"),
                bbox=dict(boxstyle="round", fc="white", alpha=0.85))


def plot_errors(ts, out_dir):
    fig, (a, b) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    a.plot(ts["t"], ts["pos_err_m"], color=EST_COLOR)
    a.set_ylabel("position error [m]")
    a.grid(alpha=0.3)
    _annotate_peak(a, ts["t"], ts["pos_err_m"], "max", "m")
    b.plot(ts["t"], ts["yaw_err_deg"], color="#9467bd")
    b.set_ylabel("yaw error [deg]")
    b.set_xlabel("time [s]")
    b.grid(alpha=0.3)
    fig.suptitle("Estimate vs ground truth")
    return _save(fig, os.path.join(out_dir, "plot_errors.png"))


def plot_profile(ts, out_dir):
    """Speed and yaw-rate profile of the ground truth (cf. thesis Fig. 6.5)."""
    fig, a = plt.subplots(figsize=(9, 4.5))
    a.plot(ts["t"], ts["speed_mps"], color=GT_COLOR, label="speed")
    a.set_ylabel("speed [m/s]", color=GT_COLOR)
    a.set_xlabel("time [s]")
    a.grid(alpha=0.3)
    _annotate_peak(a, ts["t"], ts["speed_mps"], "peak speed", "m/s", (-15, -30), "right")
    b = a.twinx()
    b.plot(ts["t"], ts["yaw_rate_dps"], color="#ff7f0e", label="yaw rate")
    b.set_ylabel("yaw rate [deg/s]", color="#ff7f0e")
    _annotate_peak(b, ts["t"], ts["yaw_rate_dps"], "peak turn rate", "deg/s", (15, -45))
    fig.suptitle("Speed and yaw-rate profile (ground truth)")
    return _save(fig, os.path.join(out_dir, "plot_profile.png"))


def plot_axes(ts, out_dir):
    fig, a = plt.subplots(figsize=(9, 4.5))
    for col, color in (("err_x_m", "#d62728"), ("err_y_m", "#2ca02c"), ("err_z_m", "#1f77b4")):
        a.plot(ts["t"], ts[col], color=color, label=col.split("_")[1])
    a.set_xlabel("time [s]")
    a.set_ylabel("error, world axes [m]")
    a.grid(alpha=0.3)
    a.legend(title="axis")
    fig.suptitle("Per-axis position error (estimate - ground truth)")
    return _save(fig, os.path.join(out_dir, "plot_axes.png"))


def plot_time_offset(ts, out_dir):
    """The core's LiDAR-IMU time offset (+-1 sigma) against the true clock offset."""
    t = ts["t"]
    est = [1e3 * v for v in ts["time_offset_est_s"]]
    std = [1e3 * v for v in ts["time_offset_std_s"]]
    true = [1e3 * v for v in ts["time_offset_true_s"]]
    fig, (a, b) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True,
                               gridspec_kw={"height_ratios": [2, 1]})
    a.fill_between(t, [e - s for e, s in zip(est, std)], [e + s for e, s in zip(est, std)],
                   color=EST_COLOR, alpha=0.2, linewidth=0, label="estimate ±1σ")
    a.plot(t, est, color=EST_COLOR, label="estimate")
    a.plot(t, true, color="black", linestyle="--", label="true (faults)")
    a.set_ylabel("time offset [ms]")
    a.grid(alpha=0.3)
    a.legend(loc="best", fontsize=9)
    err = [e - x for e, x in zip(est, true)]
    b.plot(t, err, color="#9467bd")
    b.axhline(0.0, color="black", linewidth=0.8)
    b.set_ylabel("error [ms]")
    b.set_xlabel("time [s]")
    b.grid(alpha=0.3)
    a.set_title(f"final estimate {est[-1]:+.3f} ms ± {std[-1]:.3f}, true {true[-1]:+.3f} ms",
                fontsize=10)
    fig.suptitle("LiDAR-IMU time offset (LiDAR clock minus IMU clock)")
    return _save(fig, os.path.join(out_dir, "plot_time_offset.png"))


def plot_latency(up, out_dir):
    lat = sorted(up["latency_ms"])
    p50 = lat[len(lat) // 2]
    p99 = lat[min(len(lat) - 1, int(0.99 * len(lat)))]
    fig, a = plt.subplots(figsize=(9, 4))
    a.hist(lat, bins=min(60, max(10, len(lat) // 5)), color="#17becf", edgecolor="white")
    for v, name in ((p50, "p50"), (p99, "p99")):
        a.axvline(v, color="black", linestyle="--")
        a.text(v, a.get_ylim()[1] * 0.9, f" {name} {v:.2f} ms", fontsize=9)
    a.set_xlabel("update latency [ms]")
    a.set_ylabel("updates")
    a.set_title(f"Localizer update latency ({len(lat)} updates)")
    return _save(fig, os.path.join(out_dir, "plot_latency.png"))


def plot_degeneracy(up, out_dir):
    t = up["t"]
    fig, (a, b, c) = plt.subplots(3, 1, figsize=(9, 6.5), sharex=True)
    events = [i for i, d in enumerate(up["degenerate_dirs"]) if d > 0]
    for ax in (a, b, c):
        for i in events:  # shade degenerate updates on every panel
            ax.axvspan(t[max(i - 1, 0)], t[i], color="#d62728", alpha=0.15, linewidth=0)
        ax.grid(alpha=0.3)
    a.plot(t, up["matches"], color="#2ca02c", linewidth=1)
    a.set_ylabel("matches")
    b.plot(t, up["iterations"], ".", color="#555", markersize=3)
    b.set_ylabel("iterations")
    c.step(t, up["degenerate_dirs"], color="#d62728", where="post")
    c.set_ylabel("degenerate dirs")
    c.set_xlabel("time [s]")
    a.set_title(f"{len(events)} of {len(t)} updates degenerate (shaded)", fontsize=10)
    fig.suptitle("Matches, iterations and degeneracy per update")
    return _save(fig, os.path.join(out_dir, "plot_degeneracy.png"))


def plot_road(rd, out_dir):
    """The road under the wheels along the driven path, and the suspension's answer."""
    fig, (a, b) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    s = rd["distance_m"]
    colors = {"fl": "#1f77b4", "fr": "#ff7f0e", "rl": "#2ca02c", "rr": "#d62728"}
    for w, color in colors.items():
        a.plot(s, [1e3 * z for z in rd[f"road_{w}_m"]], color=color, linewidth=0.8, label=w)
        b.plot(s, [1e3 * z for z in rd[f"susp_{w}_m"]], color=color, linewidth=0.8, label=w)
    a.set_ylabel("road height [mm]")
    a.grid(alpha=0.3)
    a.legend(title="wheel", ncol=4, fontsize=8)
    b.set_ylabel("suspension travel [mm]\n(> 0 bump)")
    b.set_xlabel("distance driven [m]")
    b.grid(alpha=0.3)
    moving = [z for z, v in zip(rd["road_rl_m"], rd["speed_mps"]) if v > 1.0] or rd["road_rl_m"]
    mean = sum(moving) / len(moving)
    std = (sum((z - mean) ** 2 for z in moving) / max(1, len(moving) - 1)) ** 0.5
    a.set_title(f"road under the wheels (rear left: std {1e3 * std:.1f} mm while driving)",
                fontsize=10)
    fig.suptitle("Road profile along the driven path (from the height field)")
    return _save(fig, os.path.join(out_dir, "plot_road.png"))


def welch_asd(x, fs, segment=1024):
    """One-sided amplitude spectral density (unit/sqrt(Hz)) by Welch's method: Hann-windowed
    segments with 50 % overlap, each with its mean removed, periodograms averaged."""
    import numpy as np
    x = np.asarray(x, dtype=float)
    n = min(segment, len(x))
    if n < 16:
        return np.zeros(0), np.zeros(0)
    w = np.hanning(n)
    scale = 1.0 / (fs * np.sum(w * w))
    acc = None
    count = 0
    for start in range(0, len(x) - n + 1, n // 2):
        seg = x[start:start + n]
        spec = np.abs(np.fft.rfft((seg - seg.mean()) * w)) ** 2 * scale
        acc = spec if acc is None else acc + spec
        count += 1
    psd = acc / count
    psd[1:-1] *= 2.0  # one-sided: fold the negative frequencies (not DC and Nyquist)
    return np.fft.rfftfreq(n, 1.0 / fs), np.sqrt(psd)


def _scenario_density(run_dir, key):
    """The scenario's IMU noise density (from scenario.yaml, a 'key: value' line), or None."""
    path = os.path.join(run_dir, "scenario.yaml")
    if not os.path.isfile(path):
        return None
    with open(path) as f:
        for line in f:
            name, _, value = line.strip().partition(":")
            if name == key:
                try:
                    return float(value)
                except ValueError:
                    return None
    return None


def plot_imu_psd(imu, run_dir):
    import numpy as np
    t = np.asarray(imu["t"])
    if len(t) < 64:
        return None
    fs = 1.0 / float(np.median(np.diff(t)))
    fig, (a, b) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    for ax, prefix, unit, key in ((a, "acc", "m/s^2", "accelerometer_noise_density"),
                                  (b, "gyr", "rad/s", "gyroscope_noise_density")):
        cols = [c for c in runio.IMU_COLUMNS if c.startswith(prefix)]
        for c, color in zip(cols, ("#1f77b4", "#2ca02c", "#d62728")):
            f, asd = welch_asd(imu[c], fs)
            ax.loglog(f[1:], asd[1:], color=color, linewidth=1, label=c.split("_")[1])
        density = _scenario_density(run_dir, key)
        if density:
            # Kalibr densities are two-sided: white noise reads sqrt(2) x density one-sided.
            ax.axhline(np.sqrt(2) * density, color="black", linestyle="--", linewidth=1,
                       label=f"white-noise floor (sqrt(2) x {density:.3g})")
        ax.set_ylabel(f"ASD [{unit}/sqrt(Hz)]")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8, loc="upper right")
    b.set_xlabel("frequency [Hz]")
    a.set_title(f"IMU samples fed to the core: {len(t)} at {fs:.0f} Hz (Welch, 1024-sample Hann)",
                fontsize=10)
    fig.suptitle("What the IMU felt: amplitude spectral density per axis")
    return _save(fig, os.path.join(run_dir, "plot_imu_psd.png"))


CONE_COLOURS = {"blue": "#1f4fd1", "yellow": "#e0b000", "orange": "#ff7f0e",
                "big_orange": "#d95f02", "unknown": "#777777"}


def plot_cone_map(est, gt, out_dir):
    """The estimated cone map (filled, its colour as read) over the true cones (rings), and
    each estimated cone's distance to the nearest true one."""
    import numpy as np
    plt = _pyplot()
    fig, (ax, hx) = plt.subplots(1, 2, figsize=(13, 5.5), gridspec_kw={"width_ratios": [2, 1]})
    for tag, xs, ys in gt:
        ax.scatter(xs, ys, s=60, facecolors="none", edgecolors=CONE_COLOURS.get(tag, "k"),
                   linewidths=1.2, label=f"true {tag} ({len(xs)})")
    for tag, xs, ys in est:
        ax.scatter(xs, ys, s=12, c=CONE_COLOURS.get(tag, "k"), marker="o",
                   label=f"mapped {tag} ({len(xs)})")
    xs_all = [x for _, xs, _ in gt + est for x in xs]
    ys_all = [y for _, _, ys in gt + est for y in ys]
    span_x = (max(xs_all) - min(xs_all)) if xs_all else 1.0
    span_y = (max(ys_all) - min(ys_all)) if ys_all else 1.0
    # A straight (acceleration) would be a line at equal scales: its axes are not to scale.
    to_scale = max(span_x, span_y) <= 6.0 * max(min(span_x, span_y), 1e-6)
    if to_scale:
        ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("Cone map (fill: colour read from the stripes; ring: true cone)" +
                 ("" if to_scale else "\naxes not to scale"))
    ax.legend(fontsize=7, loc="best")
    true_xy = np.array([(x, y) for _, xs, ys in gt for x, y in zip(xs, ys)])
    est_xy = np.array([(x, y) for _, xs, ys in est for x, y in zip(xs, ys)])
    if len(true_xy) and len(est_xy):
        d = np.sqrt(((est_xy[:, None, :] - true_xy[None, :, :]) ** 2).sum(-1)).min(axis=1)
        d_cm = 100.0 * d[d <= 0.5]
        hx.hist(d_cm, bins=30, color="#555")
        if len(d_cm):
            hx.axvline(np.percentile(d_cm, 95), color="#c62828", ls="--",
                       label=f"p95 {np.percentile(d_cm, 95):.1f} cm")
            hx.legend()
        hx.set_xlabel("distance to the nearest true cone [cm] (within 50 cm)")
        hx.set_ylabel("mapped cones")
    return _save(fig, os.path.join(out_dir, "plot_cone_map.png"))


def make_plots(run_dir):
    """Writes all plots the data allows; returns the list of PNG file names written."""
    if not os.path.isdir(run_dir):
        raise runio.RunDataError(f"{run_dir}: not a directory")
    ts = runio.read_timeseries(run_dir)
    up = None
    if os.path.exists(os.path.join(run_dir, "updates.csv")):
        up = runio.read_updates(run_dir)
    rd = None
    if os.path.exists(os.path.join(run_dir, "road.csv")):
        rd = runio.read_road(run_dir)
    _pyplot()
    written = [plot_errors(ts, run_dir), plot_profile(ts, run_dir), plot_axes(ts, run_dir)]
    if "time_offset_est_s" in ts:
        written.append(plot_time_offset(ts, run_dir))
    if up is not None:
        written += [plot_latency(up, run_dir), plot_degeneracy(up, run_dir)]
    if rd is not None:
        written.append(plot_road(rd, run_dir))
    if os.path.exists(os.path.join(run_dir, "cones.csv")) and \
            os.path.exists(os.path.join(run_dir, "cones_gt.csv")):
        written.append(plot_cone_map(runio.read_cones(os.path.join(run_dir, "cones.csv")),
                                     runio.read_cones(os.path.join(run_dir, "cones_gt.csv")),
                                     run_dir))
    if os.path.exists(os.path.join(run_dir, "imu.csv")):
        name = plot_imu_psd(runio.read_imu(run_dir), run_dir)
        if name:
            written.append(name)
    return written


def main(argv):
    if len(argv) != 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    try:
        for name in make_plots(argv[1]):
            print(os.path.join(argv[1], name))
    except runio.RunDataError as e:
        print(f"plots.py: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
