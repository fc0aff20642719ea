"""mvnav-odom's TUM and KITTI files read the way evo reads them (numpy.loadtxt, '#' comments,
space-separated: 8 and 12 columns), with the same poses as the CSV."""
import os
import subprocess
import unittest

import numpy as np

from helpers import ODOM, SAMPLE, TMP, needs_odom, read_odom_csv


def odom_file(fmt):
    out = os.path.join(TMP, f"formats_sample.{fmt}")
    subprocess.run([ODOM, SAMPLE, "--format", fmt, "-o", out], check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.PIPE)
    return out


@needs_odom
class Formats(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rows = read_odom_csv(odom_file("csv"))
        cls.t = np.array([float(r["time_s"]) for r in rows])
        cls.xy = np.array([[float(r["x_cm"]) / 100, float(r["y_cm"]) / 100] for r in rows])
        cls.yaw = np.radians([float(r["yaw_deg"]) for r in rows])

    def test_tum_is_what_evo_reads(self):
        m = np.loadtxt(odom_file("tum"), comments="#")
        self.assertEqual(m.shape, (len(self.t), 8))
        self.assertTrue(np.all(np.diff(m[:, 0]) > 0), "timestamps must increase")
        np.testing.assert_allclose(m[:, 0], self.t, atol=1e-6)
        np.testing.assert_allclose(m[:, 1:3], self.xy, atol=1e-4)
        np.testing.assert_allclose(m[:, 3], 0.0)
        np.testing.assert_allclose(np.linalg.norm(m[:, 4:8], axis=1), 1.0, atol=1e-8)
        # qx qy qz qw of a rotation about z by yaw
        np.testing.assert_allclose(2 * np.arctan2(m[:, 6], m[:, 7]), self.yaw, atol=2e-4)

    def test_kitti_is_what_evo_reads(self):
        m = np.loadtxt(odom_file("kitti"), comments="#")
        self.assertEqual(m.shape, (len(self.t), 12))
        for row, xy, yaw in zip(m, self.xy, self.yaw):
            pose = row.reshape(3, 4)
            r = pose[:, :3]
            np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-8)
            self.assertAlmostEqual(np.linalg.det(r), 1.0, places=8)
            np.testing.assert_allclose(pose[:2, 3], xy, atol=1e-4)
            self.assertAlmostEqual(np.arctan2(r[1, 0], r[0, 0]), yaw, places=3)
        with open(odom_file("kitti")) as f:
            self.assertNotIn("#", f.read(), "KITTI files carry no header")


if __name__ == "__main__":
    unittest.main()
