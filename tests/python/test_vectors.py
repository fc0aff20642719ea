"""mvnav.read_motion_vectors(): the vectors equal mvnav-odom's --dump-mvs (bit-exact to FFmpeg's
AVMotionVector export) frame for frame, B-frames included, and mv-extractor's golden dumps."""
import csv
import os
import unittest

import numpy as np

import mvnav
from helpers import BFRAMES, SAMPLE, TESTDATA, needs_odom, read_mv_log, run_odom


class VectorsTest(unittest.TestCase):
    def assert_same_as_dump(self, path):
        _, log = run_odom(path, "--refine-iterations", "0", "--max-baseline", "0")
        dumped = read_mv_log(log)
        frames = list(mvnav.read_motion_vectors(path))
        self.assertEqual([f.index for f in frames], sorted(dumped))
        vectors = 0
        for f in frames:
            time_s, picture_type, expected = dumped[f.index]
            self.assertEqual(f.time_s, time_s, f"frame {f.index}")
            self.assertEqual(f.picture_type, picture_type, f"frame {f.index}")
            self.assertEqual(f.vectors.dtype, np.int32)
            np.testing.assert_array_equal(f.vectors, expected, err_msg=f"frame {f.index}")
            vectors += len(f)
        return frames, vectors

    @needs_odom
    def test_sample_equals_dump_mvs(self):
        frames, vectors = self.assert_same_as_dump(SAMPLE)
        self.assertEqual(len(frames), 77)
        self.assertGreater(vectors, 0)
        print(f"\n{SAMPLE}: {len(frames)} frames, {vectors} vectors equal to --dump-mvs")

    @needs_odom
    def test_bframe_clip_equals_dump_mvs(self):
        frames, vectors = self.assert_same_as_dump(BFRAMES)
        types = {f.picture_type for f in frames}
        self.assertIn("B", types)
        future = sum(int((f.vectors[:, 0] > 0).sum()) for f in frames)
        self.assertGreater(future, 0, "the B-frames' future references")
        print(f"\n{BFRAMES}: {len(frames)} frames ({sorted(types)}), {vectors} vectors ({future} future) "
              "equal to --dump-mvs")

    @needs_odom
    def test_log_reads_back(self):
        # The --dump-mvs log is an input too: the same fields as the video it came from.
        _, log = run_odom(BFRAMES, "--refine-iterations", "0", "--max-baseline", "0")
        video = list(mvnav.read_motion_vectors(BFRAMES))
        with mvnav.read_motion_vectors(log, picture=True) as reader:
            self.assertFalse(reader.is_video)
            logged = list(reader)
        self.assertEqual(len(video), len(logged))
        for a, b in zip(video, logged):
            self.assertEqual((a.index, a.time_s, a.picture_type), (b.index, b.time_s, b.picture_type))
            np.testing.assert_array_equal(a.vectors, b.vectors)
            self.assertIsNone(b.picture)

    def test_golden_mv_extractor_frames(self):
        # mv-extractor's own dumps of the first ten frames (its .npy converted to CSV).
        for clip, ref in (("vid_h264.mp4", "h264"), ("vid_mpeg4_part2.mp4", "mpeg4_part2")):
            base = os.path.join(TESTDATA, "external", "mv-extractor")
            reader = mvnav.read_motion_vectors(os.path.join(base, clip))
            for i, frame in zip(range(10), reader):
                with open(os.path.join(base, "tests", "reference", ref, "motion_vectors", f"mvs-{i}.csv")) as f:
                    rows = [[int(x) for x in r] for r in list(csv.reader(f))[1:]]
                golden = np.array(rows, dtype=np.int32).reshape(-1, 10)
                np.testing.assert_array_equal(frame.vectors, golden, err_msg=f"{clip} frame {i}")
            reader.close()

    def test_pictures(self):
        with_pictures = list(mvnav.read_motion_vectors(SAMPLE, picture=True))
        without = list(mvnav.read_motion_vectors(SAMPLE))
        for a, b in zip(with_pictures, without):
            np.testing.assert_array_equal(a.vectors, b.vectors)
            self.assertIsNone(b.picture)
            self.assertEqual(a.picture.shape, (240, 320))
            self.assertEqual(a.picture.dtype, np.uint8)
            self.assertFalse(a.picture.flags.writeable)
        self.assertGreater(with_pictures[10].picture.std(), 5.0, "a textured floor, not a blank picture")

    def test_reader_properties(self):
        with mvnav.read_motion_vectors(BFRAMES) as r:
            self.assertTrue(r.is_video)
            self.assertEqual(r.codec_name, "h264")
            self.assertEqual((r.width_px, r.height_px), (640, 360))
            first = next(r)
            self.assertEqual(first.index, 0)
            self.assertEqual(r.frames_read, 1)
        self.assertEqual(list(r), [], "a closed reader ends")

    def test_frame_from_numpy(self):
        src = next(iter(mvnav.read_motion_vectors(SAMPLE, picture=True)))
        copy = mvnav.Frame(src.index, src.time_s, src.picture_type, src.vectors, src.width_px, src.height_px,
                           picture=src.picture)
        np.testing.assert_array_equal(copy.vectors, src.vectors)
        np.testing.assert_array_equal(copy.picture, src.picture)
        self.assertEqual(mvnav.VECTOR_COLUMNS[0], "source")


if __name__ == "__main__":
    unittest.main()
