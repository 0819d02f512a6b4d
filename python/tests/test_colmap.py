"""read_colmap / write_colmap against the C++ readers and writers on a
generated model: identical arrays and files after a round trip, errors with
the file and line, leaks."""
import filecmp
import gc
import tracemalloc

import numpy as np
import pytest

import ceres_asker
from ceres_asker import _core
from conftest import shared_file

FILES = {"txt": ("cameras.txt", "images.txt", "points3D.txt"),
         "bin": ("cameras.bin", "images.bin", "points3D.bin")}


def generated(workdir, fmt="txt", name="generated"):
    path = workdir / name
    _core.write_synthetic_colmap_model(str(path), fmt, 80, 7)  # the C++ writer
    return path


def assert_same_model(a, b):
    for group in ("cameras", "images", "points"):
        assert a[group].keys() == b[group].keys()
        for key in a[group]:
            x, y = a[group][key], b[group][key]
            if isinstance(x, list):
                assert len(x) == len(y)
                for u, v in zip(x, y):
                    np.testing.assert_array_equal(u, v)
            else:
                assert x.dtype == y.dtype, (group, key)
                np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("source,target", [("txt", "txt"), ("txt", "bin"),
                                           ("bin", "bin"), ("bin", "txt")])
def test_round_trip_is_identical(workdir, source, target):
    src = generated(workdir, source)
    model = ceres_asker.read_colmap(src)
    assert model.format == source
    out = workdir / "out"
    ceres_asker.write_colmap(out, model, format=target)
    back = ceres_asker.read_colmap(out)
    assert_same_model(model, back)
    assert _core.colmap_models_equal(str(src), str(out))  # C++ operator==
    if source == target:  # the C++ writer's files, byte for byte
        for f in FILES[target]:
            assert filecmp.cmp(src / f, out / f, shallow=False), f


def test_the_arrays_hold_the_model(workdir):
    m = ceres_asker.read_colmap(generated(workdir))
    n_images = m.images.image_id.size
    assert m.images.qvec.shape == (n_images, 4)
    assert m.images.points2D_offsets.shape == (n_images + 1,)
    assert m.images.points2D_offsets[-1] == m.images.points2D_xy.shape[0]
    assert m.points.track_offsets[-1] == m.points.track_image_id.size
    assert set(m.cameras.model) == {"SIMPLE_PINHOLE", "PINHOLE", "SIMPLE_RADIAL",
                                    "RADIAL", "OPENCV"}
    # 2-d points without a 3-d point (the generator adds some to each image)
    assert np.sum(m.images.points2D_point3D_id == ceres_asker.INVALID_POINT3D_ID) > 0
    # every track element names a 2-d point that names this 3-d point back
    index = {int(i): k for k, i in enumerate(m.images.image_id)}
    for p in range(m.points.point3D_id.size):
        for t in range(m.points.track_offsets[p], m.points.track_offsets[p + 1]):
            img = index[int(m.points.track_image_id[t])]
            row = m.images.points2D_offsets[img] + m.points.track_point2D_idx[t]
            assert m.images.points2D_point3D_id[row] == m.points.point3D_id[p]


def test_an_edited_model_is_written(workdir):
    m = ceres_asker.read_colmap(generated(workdir))
    m.points.xyz = m.points.xyz + 1.0
    ceres_asker.write_colmap(workdir / "moved", m, format="bin")
    back = ceres_asker.read_colmap(workdir / "moved")
    np.testing.assert_array_equal(back.points.xyz, m.points.xyz)


def test_reader_errors_name_the_file_and_line(workdir):
    src = generated(workdir)
    lines = (src / "points3D.txt").read_text().splitlines()
    k = next(i for i, line in enumerate(lines) if not line.startswith("#"))
    lines[k] = lines[k].replace(" ", " x", 1)
    (src / "points3D.txt").write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=rf"points3D.txt:{k + 1}:"):
        ceres_asker.read_colmap(src)
    with pytest.raises(FileNotFoundError):
        ceres_asker.read_colmap(workdir / "nowhere")
    (workdir / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="no COLMAP model"):
        ceres_asker.read_colmap(workdir / "empty")
    with pytest.raises(NotADirectoryError):
        ceres_asker.read_colmap(src / "cameras.txt")


def test_binary_reader_errors_name_the_byte(workdir):
    src = generated(workdir, "bin")
    data = (src / "images.bin").read_bytes()
    (src / "images.bin").write_bytes(data[:50])
    with pytest.raises(ValueError, match=r"images.bin: byte \d+"):
        ceres_asker.read_colmap(src)


def test_write_colmap_refuses_an_inconsistent_model_and_overwriting(workdir):
    m = ceres_asker.read_colmap(generated(workdir))
    ceres_asker.write_colmap(workdir / "a", m)
    with pytest.raises(FileExistsError):
        ceres_asker.write_colmap(workdir / "a", m)
    ceres_asker.write_colmap(workdir / "a", m, overwrite=True)
    bad = ceres_asker.Bunch(m)
    bad.images = ceres_asker.Bunch(m.images)
    bad.images.camera_id = m.images.camera_id + 1000
    with pytest.raises(ValueError, match="inconsistent"):
        ceres_asker.write_colmap(workdir / "b", bad)
    bad.images = ceres_asker.Bunch(m.images)
    bad.images.qvec = m.images.qvec[:, :3]
    with pytest.raises(ValueError, match=r"images.qvec: wrong shape"):
        ceres_asker.write_colmap(workdir / "b", bad)
    with pytest.raises(ValueError, match="format"):
        ceres_asker.write_colmap(workdir / "b", m, format="ply")


def test_no_leak_over_repeated_calls(workdir):
    src = generated(workdir)

    def once():
        m = ceres_asker.read_colmap(src)
        ceres_asker.write_colmap(workdir / "again", m, overwrite=True)
    for _ in range(10):
        once()
    gc.collect()
    tracemalloc.start()
    before = tracemalloc.take_snapshot()
    for _ in range(100):
        once()
    gc.collect()
    after = tracemalloc.take_snapshot()
    tracemalloc.stop()
    growth = sum(s.size_diff for s in after.compare_to(before, "filename"))
    assert growth < 64 * 1024, f"Python memory grew by {growth} bytes"


@pytest.mark.parametrize("name", ["statue_of_liberty", "ar_final_try"])
def test_shared_models_if_available(workdir, name):
    src = shared_file("colmap", name)
    model = ceres_asker.read_colmap(src)
    assert model.images.image_id.size > 0
    ceres_asker.write_colmap(workdir / "copy", model, format="bin")
    assert _core.colmap_models_equal(str(src), str(workdir / "copy"))
