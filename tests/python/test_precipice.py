"""Precipice reports through mvnav.Pipeline(precipice=...): none on the README's flat run, a
PANIC once the near bands lose their vectors, and (with mvnav-sim) at a simulated drop."""
import json
import os
import subprocess
import unittest

import numpy as np

import mvnav
from helpers import SAMPLE, TMP

SIM = os.environ.get("MVNAV_SIM")
CUT_FRAME = 40
STOP_FRAME = 72  # the sample's robot stops dead here (examples/data/forward_100cm_brick_truth.csv)


def without_near_view(frame):
    """The frame as if the floor ended below its upper half: no vector in the lower 8 MB rows
    (the three precipice bands at 240 px)."""
    v = frame.vectors
    keep = v[:, 6] < frame.height_px - 8 * 16
    return mvnav.Frame(frame.index, frame.time_s, frame.picture_type, v[keep], frame.width_px, frame.height_px)


class PrecipiceTest(unittest.TestCase):
    def test_flat_run_is_clear(self):
        pipeline = mvnav.Pipeline(precipice=True)
        self.assertEqual(pipeline.precipice_method, "planar")
        reports = [s.precipice for s in pipeline.run(SAMPLE)]
        self.assertEqual(len(reports), 77)
        driving = reports[:STOP_FRAME + 1]
        self.assertFalse(any(r.panic for r in driving), [r for r in driving if r.panic])
        # Stopping dead from 15 cm/s within a frame is faster than any braking: the planar
        # detector reads it as lost data (the fail-safe), by design (precipice.hpp, kViewLost).
        self.assertEqual({r.reason for r in reports[STOP_FRAME + 1:]}, {"view lost"})
        judged = [r for r in driving if r.judged]
        self.assertGreater(len(judged), 60, "a forward run is judged")
        r = judged[-1]
        self.assertEqual(r.state, "CLEAR")
        self.assertEqual(r.reason, "none")
        self.assertEqual(len(r.bands), 3)
        self.assertEqual(len(r.bands[2].patch_step_m), 5)
        self.assertGreater(r.band_vectors, 20)
        self.assertGreater(r.reference_step_m, 0.0)
        json.dumps(mvnav.to_dict(r))  # plain data all the way down

    def test_lost_near_view_panics(self):
        for method in ("planar", "held-reference"):
            pipeline = mvnav.Pipeline(precipice=method, method="planar" if method == "planar" else "thesis")
            reports = []
            for frame in mvnav.read_motion_vectors(SAMPLE):
                if frame.index >= CUT_FRAME:
                    frame = without_near_view(frame)
                reports.append(pipeline.push(frame, frame_period_s=0.1).precipice)
            before = [r for r in reports[:CUT_FRAME] if r.panic]
            self.assertEqual(before, [], method)
            first = next(r for r in reports if r.panic)
            self.assertLessEqual(first.frame_index, CUT_FRAME + 3, method)
            self.assertEqual(first.state, "PANIC")
            self.assertNotEqual(first.reason, "none")
            print(f"\n{method}: first PANIC at frame {first.frame_index} ({first.reason}), cut at {CUT_FRAME}")

    def test_overdue(self):
        pipeline = mvnav.Pipeline(precipice=True)
        steps = list(zip(range(20), pipeline.run(SAMPLE)))
        last = steps[-1][1]
        self.assertIsNone(pipeline.overdue(last.time_s + 0.01, commanded_forward=True))
        late = pipeline.overdue(last.time_s + 5.0, commanded_forward=True)
        self.assertTrue(late.panic)
        self.assertEqual(late.reason, "frame gap")
        with self.assertRaises(mvnav.ConfigError):
            mvnav.Pipeline().overdue(1.0)

    @unittest.skipUnless(SIM and os.path.exists(SIM), "mvnav-sim was not built")
    def test_simulated_drop(self):
        # mvnav-cliff's test clip: 15 cm/s toward a 30 cm drop 110 cm ahead of the camera's foot point.
        stamp = os.stat(SIM).st_mtime_ns  # clips of an older mvnav-sim are made again
        clip = os.path.join(TMP, f"py_edge_{stamp}.mp4")
        truth = os.path.join(TMP, f"py_edge_{stamp}_truth.csv")
        if not os.path.exists(clip):
            subprocess.run([SIM, "--surface-size-px", "512", "-q", "--still-after-s", "0", "--segment", "15,0,7",
                            "--edge-distance-cm", "110", "--edge-drop-cm", "30", "--output", clip, "--truth", truth],
                           check=True)
        reports = [s.precipice for s in mvnav.Pipeline(precipice=True).run(clip)]
        panics = [r for r in reports if r.panic]
        self.assertTrue(panics, "no PANIC before the drop")
        first = panics[0]
        self.assertEqual(first.reason, "edge")
        # The camera's foot point reaches the edge after 7.3 s: PANIC at least 15 cm (1 s) before.
        self.assertLess(first.time_s, 6.3)
        print(f"\nsimulated drop: first PANIC at frame {first.frame_index} of {len(reports)} ({first.time_s:.2f} s)")
        flat = os.path.join(TMP, f"py_flat_{stamp}.mp4")
        if not os.path.exists(flat):
            subprocess.run([SIM, "--surface-size-px", "512", "-q", "--still-after-s", "0", "--segment", "15,0,3",
                            "--output", flat], check=True)
        self.assertFalse(any(s.precipice.panic for s in mvnav.Pipeline(precipice=True).run(flat)))


if __name__ == "__main__":
    unittest.main()
