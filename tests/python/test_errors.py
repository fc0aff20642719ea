"""Errors are mvnav.Error subclasses (also ValueError / OSError / RuntimeError) carrying the
library's messages, which name the file."""
import os
import shutil
import subprocess
import unittest

import numpy as np

import mvnav
from helpers import SAMPLE, TESTDATA, TMP


class ErrorsTest(unittest.TestCase):
    def test_hierarchy(self):
        self.assertTrue(issubclass(mvnav.ConfigError, mvnav.Error))
        self.assertTrue(issubclass(mvnav.ConfigError, ValueError))
        self.assertTrue(issubclass(mvnav.FormatError, ValueError))
        self.assertTrue(issubclass(mvnav.IoError, OSError))
        self.assertTrue(issubclass(mvnav.OutputError, mvnav.IoError))
        self.assertTrue(issubclass(mvnav.DecodeError, RuntimeError))
        self.assertTrue(issubclass(mvnav.Interrupted, mvnav.Error))

    def test_missing_file_names_it(self):
        path = os.path.join(TMP, "no_such_dir", "nope.mp4")
        with self.assertRaises(mvnav.IoError) as cm:
            mvnav.read_motion_vectors(path)
        self.assertIsInstance(cm.exception, OSError)
        self.assertIn(path, str(cm.exception))
        with self.assertRaisesRegex(OSError, "nope.mp4"):
            mvnav.odometry(path)

    def test_empty_and_text_files(self):
        empty = os.path.join(TMP, "py_empty.mp4")
        open(empty, "wb").close()
        with self.assertRaisesRegex(mvnav.FormatError, r"py_empty\.mp4.* is empty"):
            mvnav.read_motion_vectors(empty)
        text = os.path.join(TMP, "py_text.mp4")
        with open(text, "w") as f:
            f.write("not a video\n" * 100)
        with self.assertRaisesRegex(mvnav.FormatError, r"py_text\.mp4' is not a video FFmpeg can read"):
            list(mvnav.read_motion_vectors(text))

    @unittest.skipUnless(shutil.which("ffmpeg"), "no ffmpeg command to write an MJPEG clip")
    def test_codec_without_vectors_is_a_decode_error(self):
        clip = os.path.join(TMP, "py_mjpeg.avi")
        subprocess.run(["ffmpeg", "-loglevel", "error", "-y", "-f", "lavfi", "-i", "testsrc=size=64x48:rate=5",
                        "-frames:v", "3", "-c:v", "mjpeg", clip], check=True)
        with self.assertRaisesRegex(mvnav.DecodeError, r"py_mjpeg\.avi.*codec 'mjpeg' cannot export") as cm:
            mvnav.read_motion_vectors(clip)
        self.assertIsInstance(cm.exception, RuntimeError)
        self.assertIsInstance(cm.exception.averror, int)

    def test_bad_log_names_file_and_line(self):
        log = os.path.join(TMP, "py_bad_log.csv")
        with open(log, "w") as f:
            f.write("frame,time_s,type,source,w,h,dst_x,dst_y,motion_x,motion_y,motion_scale,src_x,src_y,"
                    "frame_w,frame_h\n0,0,P,-1,16,16,8,8,x,0,4,8,8,320,240\n")
        with self.assertRaisesRegex(mvnav.FormatError, r"py_bad_log\.csv:2: column 'motion_x'"):
            list(mvnav.read_motion_vectors(log))

    def test_bad_camera_info(self):
        path = os.path.join(TESTDATA, "camera_info", "bad_missing_image_width.yaml")
        with self.assertRaises(mvnav.FormatError) as cm:
            mvnav.read_camera_info(path)
        self.assertIn("bad_missing_image_width.yaml", str(cm.exception))
        with self.assertRaisesRegex(mvnav.IoError, "nope.yaml"):
            mvnav.CameraSetup.from_camera_info(os.path.join(TMP, "nope.yaml"))

    def test_config_errors(self):
        with self.assertRaisesRegex(ValueError, "method 'sideways'"):
            mvnav.Pipeline(method="sideways")
        with self.assertRaisesRegex(mvnav.ConfigError, "precipice 'cliffs'"):
            mvnav.Pipeline(precipice="cliffs")
        with self.assertRaisesRegex(mvnav.ConfigError, "camera setup: height .*got -1"):
            mvnav.CameraSetup(height_m=-1.0).validate()
        with self.assertRaisesRegex(mvnav.ConfigError, "camera setup: height"):
            mvnav.Pipeline(setup=mvnav.CameraSetup(height_m=-1.0))
        with self.assertRaisesRegex(mvnav.ConfigError, r"\(N, 10\)"):
            mvnav.Frame(0, 0.0, "P", np.zeros((3, 9), dtype=np.int32), 320, 240)
        bad = np.array([[-1, 300, 16, 0, 0, 8, 8, 0, 0, 4]])
        with self.assertRaisesRegex(mvnav.ConfigError, r"vectors\[0, 1\] \(w\)"):
            mvnav.Frame(0, 0.0, "P", bad, 320, 240)

    def test_frame_size_mismatch(self):
        # A lens calibrated at 320x240 cannot analyse the 640x360 clip.
        setup = mvnav.CameraSetup.from_camera_info(os.path.join(TESTDATA, "camera_info", "ros_plumb_bob_320x240.yaml"))
        p = mvnav.Pipeline(setup=setup)
        frame = mvnav.Frame(0, 0.0, "P", np.zeros((0, 10), dtype=np.int32), 640, 360)
        with self.assertRaisesRegex(mvnav.ConfigError, "320x240, the video is 640x360"):
            p.push(frame)

    def test_no_frames(self):
        log = os.path.join(TMP, "py_header_only.csv")
        with open(log, "w") as f:
            f.write("frame,time_s,type,source,w,h,dst_x,dst_y,motion_x,motion_y,motion_scale,src_x,src_y,"
                    "frame_w,frame_h\n")
        with self.assertRaisesRegex(mvnav.FormatError, "py_header_only.csv' holds no frames"):
            mvnav.odometry(log)


if __name__ == "__main__":
    unittest.main()
