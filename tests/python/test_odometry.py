"""mvnav.odometry(): the rows of `mvnav-odom FILE`, column for column, on the README sample and
the B-frame clip, both methods; and the streaming Pipeline gives the same rows."""
import math
import os
import unittest

import numpy as np

import mvnav
from helpers import BFRAMES, SAMPLE, TESTDATA, needs_odom, read_odom_csv, run_odom

FLOATS = ["time_s", "step_cm", "step_deg", "distance_cm", "angle_deg", "x_cm", "y_cm", "yaw_deg"]
DECIMALS = {"time_s": 6}  # mvnav-odom prints time_s with 6 decimals, the rest with 4


class OdometryTest(unittest.TestCase):
    def assert_rows_equal(self, path, rows, csv_path):
        expected = read_odom_csv(csv_path)
        self.assertEqual(list(rows.dtype.names), list(mvnav.ODOMETRY_COLUMNS))
        self.assertEqual(len(rows), len(expected))
        for r, e in zip(rows, expected):
            for c in ("frame", "valid_blocks"):
                self.assertEqual(int(r[c]), int(e[c]), f"{path} frame {e['frame']} {c}")
            for c in ("type", "motion"):
                self.assertEqual(str(r[c]), e[c], f"{path} frame {e['frame']} {c}")
        # Printed as mvnav-odom prints them, the values must be the CSV's; unrounded, they
        # can differ from it by the CSV's rounding only.
        printed_diff = raw_diff = 0.0
        for c in FLOATS:
            d = DECIMALS.get(c, 4)
            csv_values = np.array([float(e[c]) for e in expected])
            printed = np.array([float(f"{v:.{d}f}") for v in rows[c]])
            printed_diff = max(printed_diff, float(np.max(np.abs(printed - csv_values))))
            raw_diff = max(raw_diff, float(np.max(np.abs(rows[c] - csv_values))))
            self.assertLessEqual(raw_diff, 0.5 * 10.0 ** -d + 1e-9, f"{path} {c}")
        self.assertLessEqual(printed_diff, 1e-6, path)
        return printed_diff, raw_diff

    def check(self, path, method, flags=(), setup=None):
        out, _ = run_odom(path, "--method", method, *flags)
        rows = mvnav.odometry(path, method=method, setup=setup)
        printed, raw = self.assert_rows_equal(path, rows, out)
        print(f"\n{path} --method {method} {' '.join(flags)}: {len(rows)} rows; max |diff| to the CSV: printed "
              f"{printed:.3g}, unrounded {raw:.3g} (the CSV's rounding); end {rows['distance_cm'][-1]:.4f} cm")
        return rows

    @needs_odom
    def test_sample_planar(self):
        rows = self.check(SAMPLE, "planar")
        self.assertAlmostEqual(rows["distance_cm"][-1], 100.0, delta=1.0)  # the README's 99.97 cm

    @needs_odom
    def test_sample_thesis(self):
        self.check(SAMPLE, "thesis")

    @needs_odom
    def test_bframe_clip_planar(self):
        rows = self.check(BFRAMES, "planar")
        self.assertIn("B", set(rows["type"]))

    @needs_odom
    def test_bframe_clip_thesis(self):
        self.check(BFRAMES, "thesis")

    @needs_odom
    def test_sample_with_a_lens_and_mount(self):
        # --camera-info and the mount flags against the same CameraSetup (cm -> m is exact here).
        lens = os.path.join(TESTDATA, "camera_info", "ros_plumb_bob_320x240.yaml")
        setup = mvnav.CameraSetup.from_camera_info(lens, height_m=0.25, offset_m=0.3)
        self.check(SAMPLE, "planar", ("--camera-info", lens, "--height-cm", "25", "--offset-cm", "30"), setup)

    @needs_odom
    def test_log_input(self):
        # A --dump-mvs log through odometry() (no pictures) against mvnav-odom on the same log.
        _, log = run_odom(SAMPLE, "--refine-iterations", "0", "--max-baseline", "0")
        out, _ = run_odom(log)
        self.assert_rows_equal(log, mvnav.odometry(log), out)

    def test_pipeline_streams_the_same_rows(self):
        rows = mvnav.odometry(SAMPLE)
        pipeline = mvnav.Pipeline()
        steps = list(pipeline.run(SAMPLE))
        self.assertEqual(len(steps), len(rows))
        for s, r in zip(steps, rows):
            for c in mvnav.ODOMETRY_COLUMNS:
                self.assertEqual(s.row[c], r[c].item(), c)
        last = steps[-1]
        self.assertEqual(pipeline.frames, len(rows))
        self.assertEqual(pipeline.setup.width_px, 320)
        self.assertAlmostEqual(last.pose.x_m * 100.0, rows["x_cm"][-1], places=12)
        self.assertAlmostEqual(last.distance_m * 100.0, rows["distance_cm"][-1], places=12)
        ok = [s for s in steps if s.planar.status == "ok"]
        self.assertGreater(len(ok), 60)
        for s in ok:
            cov = s.covariance
            self.assertEqual(cov.shape, (3, 3))
            np.testing.assert_allclose(cov, cov.T, atol=1e-18)
            self.assertTrue(np.all(np.linalg.eigvalsh(cov) > 0))
        self.assertIn(steps[20].path, ("decoded", "refined", "long-baseline"))
        self.assertTrue(math.isfinite(steps[20].step.forward_m))
        self.assertGreater(len(steps[20].analysed), 0)
        self.assertIsNone(steps[20].precipice)

    def test_setup_is_used(self):
        # A camera mounted 10 % higher sees the same pixels as 10 % more floor travel.
        base = mvnav.odometry(SAMPLE, refine_iterations=0)
        higher = mvnav.odometry(SAMPLE, setup=mvnav.CameraSetup(height_m=0.31 * 1.1, axis_distance_m=1.1),
                                refine_iterations=0)
        self.assertAlmostEqual(higher["distance_cm"][-1] / base["distance_cm"][-1], 1.1, delta=0.01)


if __name__ == "__main__":
    unittest.main()
