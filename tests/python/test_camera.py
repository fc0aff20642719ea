"""mvnav.CameraSetup: the fields of mvnav/camera.hpp (SI, units in the names), round trips
through dicts, pickle and copies, and the lens files of mvnav/io/camera_info.hpp."""
import copy
import math
import os
import pickle
import unittest

import mvnav
from helpers import TESTDATA


class CameraTest(unittest.TestCase):
    def test_defaults_are_the_thesis_rig(self):
        s = mvnav.CameraSetup()
        self.assertEqual((s.height_m, s.axis_distance_m, s.offset_m), (0.31, 1.0, 0.34))
        self.assertEqual((s.width_px, s.height_px), (320, 240))
        self.assertAlmostEqual(math.degrees(s.hfov_rad), 35.5, places=12)
        self.assertIsNone(s.intrinsics)
        self.assertTrue(s.is_ideal())
        self.assertAlmostEqual(s.pitch_rad, math.atan2(0.31, 1.0), places=15)

    def test_round_trip(self):
        s = mvnav.CameraSetup(height_m=0.25, pitch_rad=math.radians(60), hfov_rad=0.7, vfov_rad=0.55,
                              width_px=640, height_px=480, offset_m=0.2, lateral_offset_m=-0.03,
                              yaw_rad=0.05, roll_rad=-0.02)
        s.validate()
        self.assertAlmostEqual(s.pitch_rad, math.radians(60), places=12)
        self.assertFalse(s.is_ideal())
        d = s.to_dict()
        self.assertEqual(mvnav.CameraSetup(**d), s)
        self.assertEqual(mvnav.CameraSetup.from_dict(d), s)
        self.assertEqual(pickle.loads(pickle.dumps(s)), s)
        self.assertEqual(copy.deepcopy(s), s)
        t = copy.copy(s)
        t.height_m = 0.3
        self.assertNotEqual(t, s)
        self.assertEqual(s.height_m, 0.25, "a copy, not a view")
        self.assertEqual(s.ideal().yaw_rad, 0.0)

    def test_camera_info_round_trip(self):
        path = os.path.join(TESTDATA, "camera_info", "ros_plumb_bob_320x240.yaml")
        info = mvnav.read_camera_info(path)
        self.assertEqual(info.format, "ros camera_info")
        self.assertEqual((info.width_px, info.height_px), (320, 240))
        k = info.intrinsics
        self.assertEqual(k.model, "plumb_bob")
        with open(path) as f:
            text = f.read()
        same = mvnav.parse_camera_info(text, "inline")
        self.assertEqual(same.intrinsics, k)
        setup = mvnav.CameraSetup.from_camera_info(path, height_m=0.3)
        self.assertEqual(setup.height_m, 0.3)
        self.assertEqual(setup.intrinsics, k)
        d = setup.to_dict()
        self.assertEqual(d["intrinsics"]["model"], "plumb_bob")
        self.assertEqual(len(d["intrinsics"]["coeffs"]), 5)
        self.assertEqual(mvnav.CameraSetup(**d), setup)
        self.assertEqual(pickle.loads(pickle.dumps(setup)), setup)
        # The intrinsics are a copy: change one and assign it back.
        lens = setup.intrinsics
        lens.fx_px += 1.0
        self.assertNotEqual(setup.intrinsics, lens)
        setup.intrinsics = lens
        self.assertEqual(setup.intrinsics, lens)
        setup.intrinsics = None
        self.assertTrue(setup.is_ideal())

    def test_intrinsics_fields(self):
        k = mvnav.CameraIntrinsics(fx_px=300.0, fy_px=301.0, cx_px=160.5, cy_px=120.5, model="equidistant",
                                   coeffs=(0.1, -0.01, 0.001, 0.0, 0.0))
        self.assertEqual(mvnav.CameraIntrinsics(**k.to_dict()), k)
        k.validate(320, 240)
        with self.assertRaisesRegex(mvnav.ConfigError, "distortion model 'fisheye2'"):
            k.model = "fisheye2"


if __name__ == "__main__":
    unittest.main()
