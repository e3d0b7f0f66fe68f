"""Readers of real recordings: round trips through the rosbags writer and CARMEN text.

Every recording here is written by the test itself (no file from ../shared/realdata).
"""

from __future__ import annotations

import gzip
import math

import numpy as np
import pytest

from mpcshare.errors import InputError
from mpcshare.world.recordings import (
    carmen_beam_geometry,
    carmen_text,
    read_recording,
    write_bag,
)
from mpcshare.world.scan import LaserScan

N_SCANS = 12
N_BEAMS = 181


def _scans(n: int = N_SCANS, beams: int = N_BEAMS, mount=(0.0, 0.0, 0.0), period=0.1,
           rmax=8.0):
    """Scans along a curve, with every REP 117 kind of reading, and the base's poses."""
    rng = np.random.default_rng(3)
    poses = np.column_stack([np.linspace(0, 2, n), 0.3 * np.sin(np.linspace(0, 3, n)),
                             np.linspace(-0.5, 0.7, n)])
    amin, inc = carmen_beam_geometry(beams)
    scans = []
    for i in range(n):
        r = rng.uniform(0.5, 7.5, beams)
        r[5] = np.inf  # no return
        r[6] = -np.inf  # too close
        r[7] = np.nan  # invalid
        r[10:25] = np.inf
        c, s = math.cos(poses[i, 2]), math.sin(poses[i, 2])
        sp = (poses[i, 0] + c * mount[0] - s * mount[1],
              poses[i, 1] + s * mount[0] + c * mount[1], poses[i, 2] + mount[2])
        scans.append(LaserScan(angle_min=amin, angle_max=amin + (beams - 1) * inc,
                               angle_increment=inc, range_min=0.05, range_max=rmax,
                               ranges=r, pose=sp, time=i * period))
    return scans, poses


def _same_ranges(a: np.ndarray, b: np.ndarray, rtol: float) -> None:
    assert a.shape == b.shape
    for kind in (np.isnan, np.isposinf, np.isneginf):
        np.testing.assert_array_equal(kind(a), kind(b))
    fin = np.isfinite(a)
    np.testing.assert_allclose(a[fin], b[fin], rtol=rtol)


@pytest.mark.parametrize("version", [1, 2])
@pytest.mark.parametrize("kind", ["twist", "joy"])
def test_bag_round_trip_keeps_scans_poses_mount_and_commands(tmp_path, version, kind):
    mount = (0.2, -0.05, 0.1)
    scans, poses = _scans(mount=mount)
    cmds = np.column_stack([np.linspace(0.1, 0.5, N_SCANS), np.linspace(-0.3, 0.3, N_SCANS)])
    path = tmp_path / ("run.bag" if version == 1 else "run")
    write_bag(path, scans, poses, cmds, version=version, mount=mount, command_kind=kind)
    rec = read_recording(path)
    assert rec.format == f"ros{version}"
    assert rec.topics == {"scan": "/scan", "odom": "/odom", "cmd": "/cmd_vel"}
    assert rec.pose_source == "odometry" and rec.command_kind == kind
    assert len(rec) == N_SCANS
    np.testing.assert_allclose(rec.mount, mount, atol=1e-12)
    np.testing.assert_allclose(rec.poses, poses, atol=1e-9)
    np.testing.assert_allclose(rec.times, [s.time for s in scans], atol=1e-6)
    # float32 on the wire: the commands of a Joy, the ranges of every scan.
    np.testing.assert_allclose(rec.commands, cmds, rtol=1e-6 if kind == "joy" else 0)
    for a, b in zip(scans, rec.scans, strict=True):
        _same_ranges(a.ranges, b.ranges, rtol=1e-6)
        np.testing.assert_allclose(b.pose, a.pose, atol=1e-9)
        assert b.angle_min == pytest.approx(a.angle_min, rel=1e-6)
        assert b.angle_increment == pytest.approx(a.angle_increment, rel=1e-6)
        assert b.range_max == pytest.approx(a.range_max, rel=1e-6)


@pytest.mark.parametrize("version", [1, 2])
def test_bag_poses_from_tf_when_there_is_no_odometry(tmp_path, version):
    mount = (0.3, 0.0, 0.0)
    scans, poses = _scans(mount=mount)
    path = tmp_path / ("tf.bag" if version == 1 else "tf")
    write_bag(path, scans, poses, version=version, mount=mount, odom_topic=None)
    rec = read_recording(path)
    assert rec.pose_source == "tf" and rec.commands is None
    np.testing.assert_allclose(rec.poses, poses, atol=1e-9)
    np.testing.assert_allclose(rec.mount, mount, atol=1e-12)
    np.testing.assert_allclose([s.pose for s in rec.scans], [s.pose for s in scans], atol=1e-9)


def test_topics_are_found_by_type_and_named_ones_are_checked(tmp_path):
    scans, poses = _scans()
    cmds = np.zeros((N_SCANS, 2))
    path = tmp_path / "odd.bag"
    write_bag(path, scans, poses, cmds, scan_topic="/front/laser", odom_topic="/wheel_odom",
              cmd_topic="/teleop")
    rec = read_recording(path)
    assert rec.topics == {"scan": "/front/laser", "odom": "/wheel_odom", "cmd": "/teleop"}
    assert read_recording(path, scan="/front/laser").topics["scan"] == "/front/laser"
    with pytest.raises(InputError, match=r"topic '/teleop' is geometry_msgs/msg/Twist, not "
                                         r"sensor_msgs/msg/LaserScan"):
        read_recording(path, scan="/teleop")
    with pytest.raises(InputError, match=r"no topic '/scan' in the bag \(topics: /front/laser"):
        read_recording(path, scan="/scan")
    with pytest.raises(InputError, match="not nav_msgs/msg/Odometry"):
        read_recording(path, odom="/front/laser")


def test_a_bag_without_poses_holds_the_scanner_at_the_origin(tmp_path):
    scans, poses = _scans()
    path = tmp_path / "still.bag"
    write_bag(path, scans, poses, odom_topic=None, mount=(0.0, 0.0, 0.0))
    # write_bag always writes poses: rewrite its scans alone.
    path2 = tmp_path / "bare.bag"
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    src = read_recording(path)
    with Writer(path2) as w:
        c = w.add_connection("/scan", "sensor_msgs/msg/LaserScan", typestore=store)
        T = store.types
        for i, s in enumerate(src.scans):
            hdr = T["std_msgs/msg/Header"](seq=i, stamp=T["builtin_interfaces/msg/Time"](
                sec=10 + i, nanosec=0), frame_id="laser")
            m = T["sensor_msgs/msg/LaserScan"](
                header=hdr, angle_min=s.angle_min, angle_max=s.angle_max,
                angle_increment=s.angle_increment, time_increment=0.0, scan_time=0.0,
                range_min=s.range_min, range_max=s.range_max,
                ranges=s.ranges.astype(np.float32), intensities=np.zeros(0, np.float32))
            w.write(c, (10 + i) * 10**9, store.serialize_ros1(m, "sensor_msgs/msg/LaserScan"))
    rec = read_recording(path2)
    assert rec.pose_source == "none"
    np.testing.assert_array_equal(rec.poses, 0.0)
    np.testing.assert_allclose(rec.times, np.arange(N_SCANS), atol=1e-9)


@pytest.mark.parametrize("gz", [False, True])
def test_carmen_flaser_round_trip_with_nan_and_max_range_no_returns(tmp_path, gz):
    scans, poses = _scans(rmax=81.83)
    text = carmen_text(scans, poses)
    path = tmp_path / ("run.log.gz" if gz else "run.log")
    path.write_bytes(gzip.compress(text.encode()) if gz else text.encode())
    rec = read_recording(path)
    assert rec.format == "carmen" and rec.topics == {"scan": "FLASER"}
    assert len(rec) == N_SCANS and not rec.synthetic_time
    np.testing.assert_allclose(rec.times, [s.time for s in scans], atol=1e-6)
    np.testing.assert_allclose(rec.poses, poses, atol=1e-8)
    for a, b in zip(scans, rec.scans, strict=True):
        # CARMEN has no "too close" code: -inf is written as it is and read back as NaN
        # (a negative reading is invalid); +inf went out as range_max and comes back +inf.
        want = a.ranges.copy()
        want[np.isneginf(want)] = np.nan
        _same_ranges(want, b.ranges, rtol=1e-5)
        assert b.range_max == pytest.approx(81.83)
        assert b.angle_min == pytest.approx(-math.pi / 2)
        assert b.angle_increment == pytest.approx(math.radians(1.0))


def test_a_carmen_reading_beyond_any_lasers_reach_is_no_return(tmp_path):
    """A FLASER reading of 1e308 m (a writer's DBL_MAX for "nothing came back") reads as
    +inf, REP 117's no return, and the scans keep the log's own largest reading as their
    range_max; a ROBOTLASER header claiming such a maximum range is one error naming its
    line. (Break: read the 1e308 as a range: range_max becomes 1e308 and assess's geometry
    overflowed.)"""
    scans, poses = _scans()
    text = carmen_text(scans, poses).splitlines()
    at = [i for i, ln in enumerate(text) if ln.startswith("FLASER")][2]  # scan 2
    toks = text[at].split()
    toks[2 + 7] = "1e308"  # its beam 7
    text[at] = " ".join(toks)
    path = tmp_path / "huge.log"
    path.write_text("\n".join(text) + "\n")
    rec = read_recording(path)
    assert np.isposinf(rec.scans[2].ranges[7])
    assert all(s.range_max < 100 for s in rec.scans)
    scans, poses = _scans(beams=100, rmax=5.6)
    rl = carmen_text(scans, poses, message="ROBOTLASER1", odom=False).splitlines()
    at = next(i for i, ln in enumerate(rl) if ln.startswith("ROBOTLASER1"))
    toks = rl[at].split()
    toks[5] = "1e308"  # the header's maximum range
    rl[at] = " ".join(toks)
    path.write_text("\n".join(rl) + "\n")
    with pytest.raises(InputError, match="maximum range 1e"):
        read_recording(path)


def test_carmen_beam_geometry_follows_carmens_rule():
    assert carmen_beam_geometry(181) == pytest.approx((-math.pi / 2, math.pi / 180))
    assert carmen_beam_geometry(180) == pytest.approx((-math.radians(89.5), math.pi / 180))
    assert carmen_beam_geometry(361) == pytest.approx((-math.pi / 2, math.pi / 360))
    assert carmen_beam_geometry(360) == pytest.approx((-math.radians(89.75), math.pi / 360))


def test_carmen_robotlaser_states_its_geometry_and_mount(tmp_path):
    mount = (0.25, 0.0, 0.0)
    scans, poses = _scans(beams=100, mount=mount, rmax=5.6)
    path = tmp_path / "rl.log"
    path.write_text(carmen_text(scans, poses, message="ROBOTLASER1", odom=False))
    rec = read_recording(path)
    assert rec.topics == {"scan": "ROBOTLASER1"}
    np.testing.assert_allclose(rec.poses, poses, atol=1e-8)
    for a, b in zip(scans, rec.scans, strict=True):
        np.testing.assert_allclose(b.pose, a.pose, atol=1e-8)
        assert b.range_max == pytest.approx(5.6)
        assert b.angle_min == pytest.approx(a.angle_min)
        assert b.angle_increment == pytest.approx(a.angle_increment)


def test_carmen_zero_time_stamps_become_a_fixed_period(tmp_path):
    scans, poses = _scans()
    text = carmen_text(scans, poses, t0=0.0)
    text = "\n".join(" ".join(("0" if i >= len(ln.split()) - 3 and tok != "test" else tok)
                              for i, tok in enumerate(ln.split()))
                     for ln in text.splitlines()) + "\n"
    path = tmp_path / "nostamps.log"
    path.write_text(text)
    rec = read_recording(path, period=0.25)
    assert rec.synthetic_time
    np.testing.assert_allclose(rec.times, 0.25 * np.arange(N_SCANS))
    np.testing.assert_allclose(rec.poses, poses, atol=1e-8)


def test_carmen_laser_poses_come_from_odom_for_rawlaser(tmp_path):
    scans, poses = _scans(beams=50)
    lines = ["ODOM 0 0 0 0 0 0 1.0 h 1.0", "ODOM 2 0 0 0 0 0 3.0 h 3.0"]
    s = scans[0]
    rs = " ".join(f"{v:.4f}" for v in np.where(np.isfinite(s.ranges), s.ranges, 1.0))
    lines.append(f"RAWLASER1 0 {s.angle_min} 3.1 {s.angle_increment} 8.0 0.01 0 50 {rs} 0 "
                 "2.0 h 2.0")
    path = tmp_path / "raw.log"
    path.write_text("\n".join(lines) + "\n")
    rec = read_recording(path)
    assert rec.pose_source == "odometry"
    np.testing.assert_allclose(rec.poses[0], [1.0, 0.0, 0.0])


# -- bad input: one InputError naming the file and what is there -----------------------------


def test_truncated_bag(tmp_path):
    scans, poses = _scans()
    path = tmp_path / "full.bag"
    write_bag(path, scans, poses)
    cut = tmp_path / "cut.bag"
    data = path.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(InputError) as e:
        read_recording(cut)
    assert e.value.file == str(cut) and "bag" in e.value.message


def test_corrupt_bag_header(tmp_path):
    p = tmp_path / "junk.bag"
    p.write_bytes(b"#ROSBAG V2.0\n" + bytes(range(256)) * 4)
    with pytest.raises(InputError, match="bag"):
        read_recording(p)


def test_bag_with_no_scan_topic(tmp_path):
    scans, poses = _scans()
    path = tmp_path / "noscan.bag"
    write_bag(path, scans, poses, scan_topic="/scan")
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    p2 = tmp_path / "odom_only.bag"
    with Writer(p2) as w:
        c = w.add_connection("/cmd_vel", "geometry_msgs/msg/Twist", typestore=store)
        T = store.types
        m = T["geometry_msgs/msg/Twist"](linear=T["geometry_msgs/msg/Vector3"](x=1, y=0, z=0),
                                         angular=T["geometry_msgs/msg/Vector3"](x=0, y=0, z=0))
        w.write(c, 10**9, store.serialize_ros1(m, "geometry_msgs/msg/Twist"))
    with pytest.raises(InputError, match=r"no laser scan topic .* \(topics: /cmd_vel "
                                         r"\(geometry_msgs/msg/Twist\)\)"):
        read_recording(p2)


def test_corrupt_gzip(tmp_path):
    scans, poses = _scans()
    data = gzip.compress(carmen_text(scans, poses).encode())
    p = tmp_path / "cut.log.gz"
    p.write_bytes(data[: len(data) // 2])
    with pytest.raises(InputError, match="gzip"):
        read_recording(p)


def test_carmen_line_with_fewer_ranges_than_it_declares(tmp_path):
    p = tmp_path / "short.log"
    p.write_text("FLASER 181 1.0 2.0 3.0 0 0 0 0 0 0 1.0 h 1.0\n")
    with pytest.raises(InputError) as e:
        read_recording(p)
    assert e.value.key == "line 1"
    assert "declares 181 ranges but has" in e.value.message


def test_carmen_nan_pose(tmp_path):
    scans, poses = _scans()
    poses[3, 0] = np.nan
    scans[3] = LaserScan(**{**scans[3].__dict__, "pose": (np.nan, 0.0, 0.0)})
    p = tmp_path / "nanpose.log"
    p.write_text(carmen_text(scans, poses))
    with pytest.raises(InputError, match="pose is not finite"):
        read_recording(p)


def test_bag_nan_pose(tmp_path):
    scans, poses = _scans()
    poses[2, 1] = np.nan
    p = tmp_path / "nan.bag"
    write_bag(p, scans, poses)
    with pytest.raises(InputError, match=r"/odom message 2.*pose is not finite"):
        read_recording(p)


@pytest.mark.parametrize("content,match", [
    (b"", "empty file"),
    (b"hello world\n", "not a CARMEN log"),
    (b"ODOM 0 0 0 0 0 0 1 h 1\n", "no laser lines"),
    (b"\x00\x01\x02\xff" * 10, "neither a ROS bag nor a CARMEN log"),
    (b"FLASER 2 1.0 x 0 0 0 0 0 0 1 h 1\n", "'x' is not a number"),
])
def test_other_bad_files(tmp_path, content, match):
    p = tmp_path / "bad.log"
    p.write_bytes(content)
    with pytest.raises(InputError, match=match):
        read_recording(p)


def test_missing_file_and_folder_without_metadata(tmp_path):
    with pytest.raises(InputError, match="no such recording"):
        read_recording(tmp_path / "nope.bag")
    with pytest.raises(InputError, match="metadata.yaml"):
        read_recording(tmp_path)
