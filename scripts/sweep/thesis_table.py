#!/usr/bin/python3
"""The first-failing values of several sweeps next to the thesis' claims, as a markdown table.

    /usr/bin/python3 scripts/sweep/thesis_table.py results/sweeps/*/ > results/sweeps/thesis.md

Reads each SWEEP_DIR/sweep.json (written by `limo sweep`). Exit 2 on a missing or bad file.
"""
import json
import os
import sys


def row(sweep_dir):
    path = os.path.join(sweep_dir, "sweep.json")
    try:
        with open(path) as f:
            meta = json.load(f)
    except FileNotFoundError:
        raise SystemExit(f"thesis_table.py: {path}: file not found")
    except json.JSONDecodeError as e:
        raise SystemExit(f"thesis_table.py: {path}:{e.lineno}: {e.msg}")
    out = []
    for p in meta["parameters"]:
        runs = sum(v["runs"] for v in p["values"])
        failing = sum(v["failing"] for v in p["values"])
        if "works_from" in p:
            works = f"{p['works_from']} .. {p['works_to']}"
        elif p.get("nominal") is not None and p.get("first_failing") is not None:
            works = "nominal fails"
        else:
            works = "-"
        fails = ", ".join(f"{k.split('_')[1]}: {p[k]}" for k in ("fails_before", "fails_after")
                          if k in p) or "-"
        out.append(f"| {meta['name']} | {p['name']} | {p.get('first_failing') or 'none'} | "
                   f"{works} | {fails} | {failing}/{runs} | {meta.get('thesis', '')} |")
    return out


def main(argv):
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    print("| sweep | parameter | first failing (grid order) | works (around nominal) | "
          "first failure beside it | failing runs | thesis |")
    print("|---|---|---|---|---|---|---|")
    for d in argv[1:]:
        for line in row(d):
            print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
