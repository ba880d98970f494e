"""Arrays in and out: every float dtype and layout reads the same points, the views are the
cloud's own (read-only), and wrong shapes, dtypes or values are refused with a ValueError that
says what is wrong."""

import numpy as np
import pytest

import spraypath

from conftest import SAMPLE

POINTS = np.array([[0.0, 0.0, 0.0], [100.0, 0.0, 1.5], [0.0, 50.0, -2.25], [100.0, 50.0, 3.0]])


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("order", ["C", "F"])
def test_every_float_dtype_and_order_reads_the_same_points(dtype, order):
    a = np.array(POINTS, dtype=dtype, order=order)
    c = spraypath.PointCloud(a)
    assert len(c) == 4
    assert c.points.dtype == np.float32 and c.points.shape == (4, 3)
    np.testing.assert_array_equal(c.points, POINTS.astype(np.float32))
    assert c.normals is None and c.faces is None


def test_a_strided_view_reads_its_own_rows():
    big = np.arange(60, dtype=np.float64).reshape(10, 6)
    view = big[::2, 1:4]  # neither C nor Fortran contiguous
    np.testing.assert_array_equal(spraypath.PointCloud(view).points, view.astype(np.float32))


def test_the_views_are_read_only_and_outlive_nothing():
    c = spraypath.PointCloud(POINTS)
    p = c.points
    with pytest.raises(ValueError):
        p[0, 0] = 5
    del c  # the view keeps the cloud alive
    np.testing.assert_array_equal(p, POINTS.astype(np.float32))


def test_normals_and_faces():
    n = np.tile([0.0, 0.0, 1.0], (4, 1))
    f = np.array([[0, 1, 2], [1, 3, 2]], dtype=np.int64)
    c = spraypath.PointCloud(POINTS, normals=n, faces=f)
    np.testing.assert_array_equal(c.normals, n.astype(np.float32))
    assert c.faces.dtype == np.uint32
    np.testing.assert_array_equal(c.faces, f)
    with pytest.raises(ValueError, match="one row per point"):
        spraypath.PointCloud(POINTS, normals=n[:3])
    with pytest.raises(ValueError, match="names vertex 4"):
        spraypath.PointCloud(POINTS, faces=np.array([[0, 1, 4]]))
    with pytest.raises(ValueError, match="must hold integers"):
        spraypath.PointCloud(POINTS, faces=np.array([[0.0, 1.0, 2.0]]))


@pytest.mark.parametrize(
    "bad, message",
    [
        (np.zeros((4, 2)), r"\(N, 3\) array, got shape \(4, 2\)"),
        (np.zeros(12), r"\(N, 3\) array, got shape \(12,\)"),
        (np.array([[0.0, 0.0, np.nan]]), "row 0 holds a value that is not finite"),
        (np.array([[0.0, 0.0, 1.0], [0.0, np.inf, 0.0]]), "row 1 holds a value that is not finite"),
        (np.zeros((3, 3), dtype=np.int32), "float32 or float64"),
    ],
)
def test_wrong_arrays_are_refused_with_what_is_wrong(bad, message):
    with pytest.raises(ValueError, match=message):
        spraypath.PointCloud(bad)


def test_an_empty_cloud_is_a_cloud_the_planner_refuses():
    c = spraypath.PointCloud(np.zeros((0, 3)))
    assert len(c) == 0 and c.points.shape == (0, 3)
    with pytest.raises(spraypath.InputError) as e:
        spraypath.plan(c)
    assert isinstance(e.value, spraypath.Error)


def test_a_file_read_is_the_file():
    c = spraypath.read(SAMPLE)
    assert len(c) == 165966
    assert c.file == str(SAMPLE)
    assert np.isfinite(c.points).all()
    with pytest.raises(spraypath.InputError, match="nosuch.ply"):
        spraypath.read("nosuch.ply")
    with pytest.raises(spraypath.Error):
        spraypath.read(SAMPLE, units="inch")


def test_open3d_where_it_is_installed():
    o3d = pytest.importorskip("open3d", reason="Open3D is not installed (Debian: python3-open3d)")
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(POINTS))
    c = spraypath.PointCloud.from_open3d(pcd)
    np.testing.assert_array_equal(c.points, POINTS.astype(np.float32))
    back = c.to_open3d()
    np.testing.assert_allclose(np.asarray(back.points), POINTS)


def test_without_open3d_the_two_methods_say_how_to_get_it():
    try:
        import open3d  # noqa: F401
        pytest.skip("Open3D is installed: test_open3d_where_it_is_installed covers it")
    except ImportError:
        pass
    with pytest.raises(ImportError, match="python3-open3d"):
        spraypath.PointCloud(POINTS).to_open3d()
