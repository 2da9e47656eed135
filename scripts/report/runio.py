"""Reading and validating a run folder (the contract in DESIGN.md "Command line and results").

Every reader raises RunDataError with the file (and line/field) at fault; nothing is
silently defaulted.  Column schemas of the time series the runner writes are defined here
(see README.md in this folder).
"""

import csv
import json
import math
import os

# timeseries.csv: one row per ground-truth sample (e.g. 100 Hz), units in the names.
TIMESERIES_REQUIRED = ["t", "speed_mps", "yaw_rate_dps", "pos_err_m", "yaw_err_deg",
                       "err_x_m", "err_y_m", "err_z_m"]
TIMESERIES_OPTIONAL = ["err_roll_deg", "err_pitch_deg", "lateral_err_m", "rss_mb"]
# Written when the core estimated the LiDAR-IMU time offset (all three or none).
TIMESERIES_TIME_OFFSET = ["time_offset_est_s", "time_offset_std_s", "time_offset_true_s"]

# updates.csv: one row per Localizer update (one LiDAR slice).
UPDATES_REQUIRED = ["t", "latency_ms", "iterations", "matches", "degenerate_dirs"]
UPDATES_OPTIONAL = ["residual_m", "points", "corr_rx_deg", "corr_ry_deg", "corr_rz_deg",
                    "corr_x_m", "corr_y_m", "corr_z_m", "vel_x_mps", "vel_y_mps", "vel_z_mps",
                    "bias_acc_x", "bias_acc_y", "bias_acc_z", "bias_gyr_x", "bias_gyr_y",
                    "bias_gyr_z"]

# road.csv: what the car felt on a modelled road (or with vibration sources on), one row per
# ground-truth sample; wheels fl, fr, rl, rr.
ROAD_REQUIRED = ["t", "distance_m", "speed_mps", "road_fl_m", "road_fr_m", "road_rl_m",
                 "road_rr_m", "susp_fl_m", "susp_fr_m", "susp_rl_m", "susp_rr_m"]
ROAD_OPTIONAL = ["wheels_on_ground", "acc_z_mps2"]

# Renders the C++ side writes into the run folder (all optional for the report).
RENDER_FILES = ["top.png", "map.png", "cones.png", "cone_scan.png"]
RENDER_GLOB_PREFIX = "chase_"  # chase_000.png, chase_001.png, ...


class RunDataError(Exception):
    """A run-folder file is missing or malformed; the message names the file and place."""


def _finite(value, where):
    try:
        x = float(value)
    except ValueError:
        raise RunDataError(f"{where}: '{value}' is not a number") from None
    if not math.isfinite(x):
        raise RunDataError(f"{where}: value '{value}' is not finite")
    return x


def read_csv_table(path, required, optional=(), time_column="t"):
    """Reads a CSV with a header into {column: [floats]}; checks the columns, that every
    value is a finite number and that time never goes backwards."""
    if not os.path.isfile(path):
        raise RunDataError(f"{path}: file not found")
    with open(path, newline="") as f:
        reader = csv.reader(f)
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            raise RunDataError(f"{path}: empty file (no header)") from None
        missing = [c for c in required if c not in header]
        if missing:
            raise RunDataError(f"{path}:1: missing column(s) {', '.join(missing)}")
        unknown = [c for c in header if c not in required and c not in optional]
        if unknown:
            raise RunDataError(f"{path}:1: unknown column(s) {', '.join(unknown)}")
        if len(set(header)) != len(header):
            raise RunDataError(f"{path}:1: repeated column name")
        table = {c: [] for c in header}
        for lineno, row in enumerate(reader, start=2):
            if not row or all(not cell.strip() for cell in row):
                continue
            if len(row) != len(header):
                raise RunDataError(
                    f"{path}:{lineno}: {len(row)} fields, header has {len(header)}")
            for c, cell in zip(header, row):
                table[c].append(_finite(cell.strip(), f"{path}:{lineno}: column '{c}'"))
            ts = table[time_column]
            if len(ts) >= 2 and ts[-1] < ts[-2]:
                raise RunDataError(
                    f"{path}:{lineno}: time goes backwards ({ts[-2]} -> {ts[-1]})")
    if not table[time_column]:
        raise RunDataError(f"{path}: no data rows")
    return table


def read_timeseries(run_dir):
    path = os.path.join(run_dir, "timeseries.csv")
    table = read_csv_table(path, TIMESERIES_REQUIRED,
                           TIMESERIES_OPTIONAL + TIMESERIES_TIME_OFFSET)
    present = [c for c in TIMESERIES_TIME_OFFSET if c in table]
    if present and len(present) != len(TIMESERIES_TIME_OFFSET):
        missing = [c for c in TIMESERIES_TIME_OFFSET if c not in table]
        raise RunDataError(f"{path}:1: time offset columns come together; missing "
                           f"{', '.join(missing)}")
    return table


IMU_COLUMNS = ("t", "acc_x_mps2", "acc_y_mps2", "acc_z_mps2",
               "gyr_x_radps", "gyr_y_radps", "gyr_z_radps")


def read_imu(run_dir):
    """imu.csv: the IMU samples the core got (README.md, 'imu.csv')."""
    return read_csv_table(os.path.join(run_dir, "imu.csv"), IMU_COLUMNS)


def read_updates(run_dir):
    return read_csv_table(os.path.join(run_dir, "updates.csv"), UPDATES_REQUIRED,
                          UPDATES_OPTIONAL)


def read_road(run_dir):
    return read_csv_table(os.path.join(run_dir, "road.csv"), ROAD_REQUIRED, ROAD_OPTIONAL)


def read_tum(path):
    """TUM trajectory: 't x y z qx qy qz qw' per line, '#' comments. Returns list of tuples."""
    if not os.path.isfile(path):
        raise RunDataError(f"{path}: file not found")
    rows = []
    with open(path) as f:
        for lineno, line in enumerate(f, start=1):
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            parts = line.split()
            if len(parts) != 8:
                raise RunDataError(f"{path}:{lineno}: expected 8 fields, got {len(parts)}")
            vals = tuple(_finite(p, f"{path}:{lineno}") for p in parts)
            if rows and vals[0] < rows[-1][0]:
                raise RunDataError(f"{path}:{lineno}: time goes backwards")
            rows.append(vals)
    if not rows:
        raise RunDataError(f"{path}: no poses")
    return rows


CONE_TAGS = ("blue", "yellow", "orange", "big_orange", "unknown")


def read_cones(path):
    """A cone map in the EUFS CSV layout (tag,x,y,...; car_start and midpoint rows skipped).
    Returns [(tag, xs, ys)] per tag present, in CONE_TAGS order."""
    if not os.path.isfile(path):
        raise RunDataError(f"{path}: file not found")
    by_tag = {t: ([], []) for t in CONE_TAGS}
    with open(path, newline="") as f:
        rows = csv.reader(f)
        header = next(rows, None)
        if not header or header[:3] != ["tag", "x", "y"]:
            raise RunDataError(f"{path}:1: header must start with tag,x,y")
        for lineno, row in enumerate(rows, start=2):
            if not row or row[0] in ("car_start", "midpoint"):
                continue
            if row[0] not in by_tag:
                raise RunDataError(f"{path}:{lineno}: unknown tag '{row[0]}'")
            if len(row) < 3:
                raise RunDataError(f"{path}:{lineno}: expected tag,x,y")
            by_tag[row[0]][0].append(_finite(row[1], f"{path}:{lineno}"))
            by_tag[row[0]][1].append(_finite(row[2], f"{path}:{lineno}"))
    return [(t, xs, ys) for t, (xs, ys) in by_tag.items() if xs]


def read_metrics(run_dir):
    path = os.path.join(run_dir, "metrics.json")
    if not os.path.isfile(path):
        raise RunDataError(f"{path}: file not found")
    try:
        with open(path) as f:
            metrics = json.load(f)
    except json.JSONDecodeError as e:
        raise RunDataError(f"{path}:{e.lineno}: invalid JSON ({e.msg})") from None
    if not isinstance(metrics, dict):
        raise RunDataError(f"{path}: top level must be an object")
    for key in ("scenario", "pass"):
        if key not in metrics:
            raise RunDataError(f"{path}: missing field '{key}'")
    if metrics["pass"] is not None and not isinstance(metrics["pass"], bool):
        raise RunDataError(f"{path}: field 'pass' must be true, false or null (no criteria)")
    failures = metrics.get("failures", [])
    if not isinstance(failures, list) or not all(isinstance(x, str) for x in failures):
        raise RunDataError(f"{path}: field 'failures' must be a list of strings")
    return metrics


def render_files(run_dir):
    """The render PNGs present in the run folder, in report order."""
    names = [n for n in RENDER_FILES if os.path.isfile(os.path.join(run_dir, n))]
    chase = sorted(n for n in os.listdir(run_dir)
                   if n.startswith(RENDER_GLOB_PREFIX) and n.endswith(".png"))
    return names[:1] + chase + names[1:]
