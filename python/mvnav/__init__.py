"""libmvnav from Python: motion vectors of a video, visual odometry and precipice detection.

    import mvnav
    for frame in mvnav.read_motion_vectors("run.mp4"):
        print(frame.index, frame.picture_type, frame.vectors.shape)   # (N, 10) int32
    rows = mvnav.odometry("run.mp4")                 # what `mvnav-odom run.mp4` prints
    print(rows["distance_cm"][-1])

Errors are mvnav.Error subclasses carrying the library's messages: ConfigError and
FormatError are also ValueError, IoError (and OutputError) OSError, DecodeError and
Interrupted RuntimeError.
"""
import math
import os

import numpy as np

from ._mvnav import (  # noqa: F401  (the public names of the extension)
    __version__,
    BandEvidence,
    CameraInfo,
    CameraIntrinsics,
    CameraSetup,
    ConfigError,
    DecodeError,
    Error,
    FormatError,
    Frame,
    Interrupted,
    IoError,
    MotionVectorReader,
    ODOMETRY_COLUMNS,
    OdometryStep,
    OutputError,
    Pipeline,
    PipelineStep,
    PlanarStep,
    Pose2,
    PrecipiceReport,
    RefineStats,
    TrendLine,
    VECTOR_COLUMNS,
    parse_camera_info,
    read_camera_info,
    set_ffmpeg_log_quiet,
)
from . import _mvnav

__all__ = [
    "BandEvidence", "CameraInfo", "CameraIntrinsics", "CameraSetup", "ConfigError", "DecodeError", "Error",
    "FormatError", "Frame", "Interrupted", "IoError", "MotionVectorReader", "ODOMETRY_COLUMNS", "ODOMETRY_DTYPE",
    "OdometryStep",
    "OutputError", "Pipeline", "PipelineStep", "PlanarStep", "Pose2", "PrecipiceReport", "RefineStats",
    "TrendLine", "VECTOR_COLUMNS", "odometry", "parse_camera_info", "read_camera_info", "read_motion_vectors",
    "set_ffmpeg_log_quiet", "to_dict",
]

# The dtype of odometry()'s rows: mvnav-odom's CSV columns, in its order.
ODOMETRY_DTYPE = np.dtype([
    ("frame", np.int64), ("time_s", np.float64), ("type", "U1"), ("motion", "U8"), ("valid_blocks", np.int32),
    ("step_cm", np.float64), ("step_deg", np.float64), ("distance_cm", np.float64), ("angle_deg", np.float64),
    ("x_cm", np.float64), ("y_cm", np.float64), ("yaw_deg", np.float64),
])


def read_motion_vectors(path, picture=False, threads=1):
    """Iterates the frames of a video (or of a mvnav-odom --dump-mvs log) in display order.

    Each Frame has .index, .time_s, .picture_type ('I', 'P', 'B' or '?'), .vectors (an (N, 10)
    int32 array in mv-extractor's column order: source, w, h, src_x, src_y, dst_x, dst_y,
    motion_x, motion_y, motion_scale, as FFmpeg exports them) and .picture (the decoded luma
    as a (height, width) uint8 array with picture=True, else None; a log has no pictures).
    """
    return MotionVectorReader(os.fspath(path), picture, threads)


def _pipeline_run(self, source, threads=1, commanded_forward=False):
    """Yields self.push(frame) for every frame of `source`: a path (read with pictures, as
    mvnav-odom does; the frame period goes to the precipice detector) or an iterable of Frames."""
    if isinstance(source, (str, os.PathLike)):
        reader = read_motion_vectors(source, picture=True, threads=threads)
        period = 1.0 / reader.frame_rate_hz if reader.frame_rate_hz > 0 else math.nan
        with reader:
            for frame in reader:
                yield self.push(frame, commanded_forward=commanded_forward, frame_period_s=period)
    else:
        for frame in source:
            yield self.push(frame, commanded_forward=commanded_forward)


Pipeline.run = _pipeline_run


def odometry(path, method="planar", setup=None, refine_iterations=None, max_baseline=None,
             search_range_px=None, threads=1):
    """The rows `mvnav-odom PATH` writes, as a numpy structured array with its CSV column
    names (frame, time_s, type, motion, valid_blocks, step_cm, step_deg, distance_cm,
    angle_deg, x_cm, y_cm, yaw_deg), unrounded. PATH is a video or a --dump-mvs log.

    method: 'planar' or 'thesis'; setup: a CameraSetup (None: the thesis rig; the frame
    size is the video's); the other arguments are mvnav-odom's flags of the same names
    (None: its defaults; search_range_px by codec, as mvnav-odom).
    """
    reader = read_motion_vectors(path, picture=True, threads=threads)
    if search_range_px is None:
        search_range_px = _mvnav._odometry_search_range_px(reader.codec_name)
    kwargs = {"setup": setup, "method": method, "search_range_px": search_range_px}
    if refine_iterations is not None:
        kwargs["refine_iterations"] = refine_iterations
    if max_baseline is not None:
        kwargs["max_baseline"] = max_baseline
    pipeline = Pipeline(**kwargs)
    rows = []
    with reader:
        for frame in reader:
            r = pipeline.push(frame).row
            rows.append(tuple(r[c] for c in ODOMETRY_COLUMNS))
    if not rows:
        raise FormatError(f"'{os.fspath(path)}' holds no frames")
    return np.array(rows, dtype=ODOMETRY_DTYPE)


def to_dict(obj):
    """A read-only result (PipelineStep, PrecipiceReport, PlanarStep, ...) as plain dicts,
    lists and floats, e.g. for json.dumps()."""
    if isinstance(obj, (bool, int, float, str)) or obj is None:
        return obj
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (list, tuple)):
        return [to_dict(x) for x in obj]
    if isinstance(obj, dict):
        return {k: to_dict(v) for k, v in obj.items()}
    if isinstance(obj, Frame):
        return {"index": obj.index, "time_s": obj.time_s, "picture_type": obj.picture_type,
                "width_px": obj.width_px, "height_px": obj.height_px, "vectors": obj.vectors.tolist()}
    if hasattr(obj, "to_dict"):
        return obj.to_dict()
    names = [n for n, v in vars(type(obj)).items() if isinstance(v, property) and not n.startswith("_")]
    return {n: to_dict(getattr(obj, n)) for n in names}
