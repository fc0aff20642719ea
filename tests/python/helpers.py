"""Shared bits of the Python module's tests: where the data is, mvnav-odom's outputs (run
once per input and flags, cached in the test tmp dir), and a parser of its --dump-mvs log."""
import csv
import hashlib
import os
import subprocess
import unittest

import numpy as np

SOURCE_DIR = os.environ.get("MVNAV_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
TESTDATA = os.environ.get("MVNAV_TESTDATA_DIR", os.path.join(SOURCE_DIR, "tests", "data"))
TMP = os.environ.get("MVNAV_TEST_TMP_DIR", "/tmp")
ODOM = os.environ.get("MVNAV_ODOM")

# The README's sample run (mpeg4, P-frames) and the shared B-frame clip (raw H.264 with
# B-frames and future references, no container timestamps).
SAMPLE = os.path.join(SOURCE_DIR, "examples", "data", "forward_100cm_brick.mp4")
BFRAMES = os.path.join(TESTDATA, "external", "mv-extractor", "vid_h264.264")

needs_odom = unittest.skipUnless(ODOM, "mvnav-odom was not built (MVNAV_ODOM unset)")


def run_odom(input_path, *flags):
    """(trajectory CSV path, --dump-mvs log path) of `mvnav-odom INPUT FLAGS`, made once."""
    # Keyed by the tool's build too: a rebuilt mvnav-odom never serves an older run's rows.
    stamp = os.stat(ODOM)
    key = hashlib.sha1("\0".join((input_path, str(stamp.st_mtime_ns), str(stamp.st_size)) + flags).encode())
    key = key.hexdigest()[:12]
    out = os.path.join(TMP, f"odom_{key}.csv")
    log = os.path.join(TMP, f"odom_{key}_mvs.csv")
    if not (os.path.exists(out) and os.path.exists(log)):
        # mvnav-odom commits each file atomically, so a concurrent run never sees half a file.
        subprocess.run([ODOM, input_path, "-o", out, "--dump-mvs", log, *flags], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    return out, log


def read_odom_csv(path):
    with open(path, newline="") as f:
        return [row for row in csv.DictReader(line for line in f if not line.startswith("#"))]


def read_mv_log(path):
    """{frame: (time_s, type, (N, 10) int32 array in mv-extractor's order)} of a --dump-mvs log."""
    order = ["source", "w", "h", "src_x", "src_y", "dst_x", "dst_y", "motion_x", "motion_y", "motion_scale"]
    frames = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(line for line in f if not line.startswith("#")):
            i = int(row["frame"])
            if i not in frames:
                frames[i] = (float(row["time_s"]), row["type"], [])
            if row["source"] != "":
                frames[i][2].append([int(row[c]) for c in order])
    return {i: (t, ty, np.array(v, dtype=np.int32).reshape(-1, 10)) for i, (t, ty, v) in frames.items()}
