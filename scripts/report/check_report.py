#!/usr/bin/python3
"""Checks an HTML report: every referenced local file exists, nothing is fetched from the
network, every referenced PNG is a readable, non-trivial image (more than one colour), and
optionally that given colours appear in given PNGs.

    /usr/bin/python3 scripts/report/check_report.py REPORT.html [--color PNG=RRGGBB[,RRGGBB]]...
        [--tolerance N] [--min-pixels N]

--color top.png=ff00ff,00ff00 requires at least --min-pixels (default 20) pixels within
--tolerance (default 40, per channel) of each colour in top.png (path relative to the
report).  Exit status 0 when every check passes, 1 when one fails (each problem printed),
2 on bad usage.
"""

import argparse
import os
import sys
from html.parser import HTMLParser
from urllib.parse import unquote, urlparse

import numpy as np
from PIL import Image


class _Refs(HTMLParser):
    def __init__(self):
        super().__init__()
        self.refs = []

    def handle_starttag(self, tag, attrs):
        for name, value in attrs:
            if name in ("src", "href") and value:
                self.refs.append((tag, value))


def _rgb(path):
    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"))


def _parse_color(text):
    text = text.strip().lstrip("#")
    if len(text) != 6:
        raise ValueError(f"colour '{text}' is not RRGGBB")
    return tuple(int(text[i:i + 2], 16) for i in (0, 2, 4))


def check(report, colors=(), tolerance=40, min_pixels=20):
    """Returns the list of problems found (empty: the report is good)."""
    problems = []
    if not os.path.isfile(report):
        return [f"{report}: file not found"]
    base = os.path.dirname(os.path.abspath(report))
    parser = _Refs()
    with open(report, encoding="utf-8") as f:
        parser.feed(f.read())
    pngs = set()
    for tag, ref in parser.refs:
        url = urlparse(ref)
        if url.scheme in ("http", "https", "ftp") or ref.startswith("//"):
            problems.append(f"{report}: <{tag}> refers to the network: {ref}")
            continue
        if url.scheme or ref.startswith("#"):
            continue  # mailto:, data:, in-page anchors
        path = os.path.normpath(os.path.join(base, unquote(url.path)))
        if not os.path.isfile(path):
            problems.append(f"{report}: <{tag}> refers to a missing file: {ref}")
        elif path.lower().endswith(".png"):
            pngs.add(path)
    for path in sorted(pngs):
        try:
            px = _rgb(path)
        except Exception as e:  # any decoding failure is a broken image
            problems.append(f"{path}: not a readable PNG ({e})")
            continue
        if px.size == 0 or len(np.unique(px.reshape(-1, 3), axis=0)) < 2:
            problems.append(f"{path}: image is a single colour")
    for png, wanted in colors:
        path = os.path.normpath(os.path.join(base, png))
        if not os.path.isfile(path):
            problems.append(f"{path}: missing (colour check)")
            continue
        px = _rgb(path).reshape(-1, 3).astype(int)
        for c in wanted:
            n = int(np.sum(np.all(np.abs(px - np.array(c)) <= tolerance, axis=1)))
            if n < min_pixels:
                problems.append(f"{path}: colour #{c[0]:02x}{c[1]:02x}{c[2]:02x} found in "
                                f"{n} pixels, expected at least {min_pixels}")
    return problems


def main(argv):
    ap = argparse.ArgumentParser(description="Check an HTML report and its images.")
    ap.add_argument("report")
    ap.add_argument("--color", action="append", default=[], metavar="PNG=RRGGBB[,RRGGBB]")
    ap.add_argument("--tolerance", type=int, default=40)
    ap.add_argument("--min-pixels", type=int, default=20)
    args = ap.parse_args(argv[1:])
    colors = []
    try:
        for spec in args.color:
            png, sep, cols = spec.partition("=")
            if not sep or not png:
                raise ValueError(f"--color '{spec}' is not PNG=RRGGBB[,RRGGBB]")
            colors.append((png, [_parse_color(c) for c in cols.split(",")]))
    except ValueError as e:
        print(f"check_report.py: {e}", file=sys.stderr)
        return 2
    problems = check(args.report, colors, args.tolerance, args.min_pixels)
    for p in problems:
        print(p)
    if not problems:
        print(f"{args.report}: OK")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
