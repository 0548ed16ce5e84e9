"""The Python module against the command line: NumPy round trips, images equal bit for bit to
the CLI's EXR, errors with the CLI's messages, a Renderer over an orbit, Ctrl-C, the GIL."""
import _thread
import json
import math
import os
import pathlib
import subprocess
import threading
import time

import numpy as np
import pytest

import volflow

VOLFLOW_EXE = os.environ.get("VF_VOLFLOW_EXE")
SOURCE_DIR = pathlib.Path(os.environ.get("VF_SOURCE_DIR", pathlib.Path(__file__).parents[2]))
REAL_DATA = SOURCE_DIR.parent / "shared" / "data" / "real"

# One tet with a scalar per vertex, the command line tests' smallest scene.
TET_OFF = "4 1\n0 0 0 0\n1 0 0 1\n0 1 0 0.5\n0 0 1 0.2\n0 1 2 3\n"


def tiny_mesh():
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=np.float32)
    tets = np.array([[0, 1, 2, 3]])
    return volflow.Mesh(points, tets, {"scalar": np.array([0, 1, 0.5, 0.2])})


def ramp_volume(n=12):
    k, j, i = np.meshgrid(np.arange(n), np.arange(n), np.arange(n), indexing="ij")
    return ((i + 2 * j + 3 * k) / (6.0 * (n - 1))).astype(np.float32)


def run_cli(*args):
    assert VOLFLOW_EXE, "VF_VOLFLOW_EXE names the volflow command (set by ctest)"
    return subprocess.run([VOLFLOW_EXE, *map(str, args)], capture_output=True, text=True)


def test_mesh_round_trip_is_zero_copy_and_read_only():
    mesh = tiny_mesh()
    assert mesh.points.shape == (4, 3) and mesh.points.dtype == np.float32
    assert mesh.tets.dtype == np.int32 and mesh.tets.tolist() == [[0, 1, 2, 3]]
    np.testing.assert_array_equal(mesh.fields["scalar"], np.float32([0, 1, 0.5, 0.2]))
    # Views of the mesh's own memory: two views share it, and neither can write it.
    assert np.shares_memory(mesh.points, mesh.points)
    assert not mesh.points.flags.writeable
    with pytest.raises(ValueError):
        mesh.points[0, 0] = 5.0
    # The views keep the mesh alive.
    points = tiny_mesh().points
    assert points[1, 0] == 1.0


def test_volume_round_trip_and_reading_files(tmp_path):
    array = ramp_volume()
    volume = volflow.Volume(array, spacing=(0.5, 1, 2), origin=(1, 2, 3))
    np.testing.assert_array_equal(volume.array, array)
    assert volume.spacing == (0.5, 1.0, 2.0) and volume.origin == (1.0, 2.0, 3.0)
    # A raw file with its sidecar reads back as array[z, y, x].
    array.tofile(tmp_path / "v.raw")
    (tmp_path / "v.json").write_text(
        json.dumps({"file": "v.raw", "dims": [12, 12, 12], "type": "f32"}))
    read = volflow.read(tmp_path / "v.json")
    assert isinstance(read, volflow.Volume)
    np.testing.assert_array_equal(read.array, array)
    (tmp_path / "tet.off").write_text(TET_OFF)
    mesh = volflow.read(str(tmp_path / "tet.off"))
    assert isinstance(mesh, volflow.Mesh) and mesh.tets.shape == (1, 4)


def test_image_equals_the_cli_exr_bit_for_bit(tmp_path):
    (tmp_path / "tet.off").write_text(TET_OFF)
    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps({
        "mesh": "tet.off",
        "transfer_function": {"preset": "Cool to Warm", "opacity": [[0, 0.5], [1, 2.0]]},
        "camera": {"position": [0.3, 0.3, 4], "focal_point": [0.3, 0.3, 0],
                   "view_up": [0, 1, 0]},
        "image": {"width": 40, "height": 30}}))
    result = run_cli("render", scene, "-o", tmp_path / "cli.exr")
    assert result.returncode == 0, result.stderr
    cli = volflow.read_image(tmp_path / "cli.exr")
    image = volflow.render(scene)
    assert image.shape == (30, 40, 4) and image.dtype == np.float32
    assert image.flags.c_contiguous and image.flags.owndata is False  # the image's own pixels
    np.testing.assert_array_equal(image, cli)
    assert image[..., 3].max() > 0.1
    # Premultiplied: no colour exceeds its alpha (the preset's colours are at most 1).
    assert np.all(image[..., :3] <= image[..., 3:4] + 1e-6)
    # The same scene from NumPy arrays and dicts gives the same bits.
    again = volflow.render(tiny_mesh(), size=(40, 30),
                           camera={"position": [0.3, 0.3, 4], "focal_point": [0.3, 0.3, 0],
                                   "view_up": [0, 1, 0]},
                           transfer_function={"preset": "Cool to Warm",
                                              "opacity": [[0, 0.5], [1, 2.0]]})
    np.testing.assert_array_equal(again, cli)
    # Row 0 is the top: the vertex at y = 1 projects to row 5.2 and the lowest one (the apex,
    # nearer the camera) to row 20.6 of 30; upside down they would be rows 9.4 and 24.8.
    rows = np.nonzero(image[..., 3].max(axis=1) > 0.001)[0]
    assert 4 <= rows.min() <= 6 and 19 <= rows.max() <= 21, (rows.min(), rows.max())


def test_volume_renders_with_bricks_like_the_cli(tmp_path):
    array = ramp_volume()
    array.tofile(tmp_path / "v.raw")
    (tmp_path / "v.json").write_text(
        json.dumps({"file": "v.raw", "dims": [12, 12, 12], "type": "f32"}))
    result = run_cli("render", tmp_path / "v.json", "--size", "24x24", "--colormap", "Grayscale",
                     "-o", tmp_path / "cli.exr")
    assert result.returncode == 0, result.stderr
    assert "bricks" in result.stdout
    image, stats = volflow.render(volflow.Volume(array), size=(24, 24),
                                  transfer_function={"preset": "Grayscale"}, stats=True)
    assert stats["method"] == "bricks"
    np.testing.assert_array_equal(image, volflow.read_image(tmp_path / "cli.exr"))


def test_errors_carry_the_cli_messages(tmp_path):
    with pytest.raises(OSError, match="nope.vtu: no such file"):
        volflow.render(tmp_path / "nope.vtu")
    with pytest.raises(OSError, match="no such file"):
        volflow.read(tmp_path / "nope.off")
    mesh = tiny_mesh()
    with pytest.raises(ValueError, match="camera.view_up"):
        volflow.render(mesh, camera={"position": [0, 0, 5], "focal_point": [0, 0, 0],
                                     "view_up": [0, 0, 1]})
    with pytest.raises(ValueError, match="render.integrator"):
        volflow.render(mesh, integrator="simpson")
    with pytest.raises(ValueError, match="transfer_function.preset"):
        volflow.render(mesh, transfer_function={"preset": "Jet"})
    with pytest.raises(ValueError, match="image.width"):
        volflow.render(mesh, size=(0, 10))
    with pytest.raises(ValueError, match="unknown key"):
        volflow.render(mesh, camera={"position": [0, 0, 5], "focal_point": [0, 0, 0],
                                     "colour": 1})
    with pytest.raises(ValueError, match="outside"):
        volflow.Mesh(np.zeros((3, 3)), np.array([[0, 1, 2, 3]]))
    with pytest.raises(ValueError, match="one value per point"):
        volflow.Mesh(np.zeros((4, 3)), np.array([[0, 1, 2, 3]]), {"s": np.zeros(3)})
    bad = tmp_path / "bad.off"
    bad.write_text("4 1\n0 0 0 0\n")
    with pytest.raises(ValueError, match="bad.off"):
        volflow.read(bad)
    with pytest.raises(ValueError, match=r"\.jpg"):
        volflow.write_image(tmp_path / "x.jpg", np.zeros((2, 2, 4), np.float32))
    with pytest.raises(TypeError):
        volflow.render(42)


def test_renderer_reused_over_an_orbit():
    mesh = tiny_mesh()
    renderer = volflow.Renderer(mesh, size=(32, 32), threads=2)
    assert renderer.method == "zsweep"
    base = renderer.camera
    focal = np.array(base["focal_point"])
    offset = np.array(base["position"]) - focal
    images = []
    for degrees in (0, 90, 180, 270):
        a = math.radians(degrees)
        # About the view-up (y): the camera goes round the tet.
        turned = [offset[0] * math.cos(a) + offset[2] * math.sin(a), offset[1],
                  -offset[0] * math.sin(a) + offset[2] * math.cos(a)]
        camera = dict(base, position=(focal + turned).tolist())
        image = renderer.render(camera)
        np.testing.assert_array_equal(image, volflow.render(mesh, size=(32, 32), camera=camera))
        images.append(image)
    assert all(np.abs(images[0] - other).max() > 0.01 for other in images[1:])
    # Another size with the same setup.
    assert renderer.render(size=(16, 8)).shape == (8, 16, 4)


def test_compare_and_write_image(tmp_path):
    image = volflow.render(tiny_mesh(), size=(20, 20))
    metrics = volflow.compare(image, image)
    assert metrics["identical"] and metrics["max_abs"] == 0.0 and metrics["psnr"] == math.inf
    other = image.copy()
    other[3, 5, 1] += 0.25
    metrics = volflow.compare(image, other, tolerance=0.1)
    assert metrics["max_abs_pixel"] == (5, 3)
    assert metrics["pixels_over_tolerance"] == 1
    assert abs(metrics["channels"]["g"]["max_abs"] - 0.25) < 1e-6
    volflow.write_image(tmp_path / "a.exr", image)
    np.testing.assert_array_equal(volflow.read_image(tmp_path / "a.exr"), image)
    volflow.write_image(tmp_path / "a.png", image)
    assert volflow.compare(tmp_path / "a.png", image)["max_abs"] <= 1 / 255 + 1e-6
    with pytest.raises(ValueError, match="size"):
        volflow.compare(image, image[:10])


def long_render_args():
    spx = REAL_DATA / "spx" / "spx.off"
    if not spx.exists():
        pytest.skip(f"real data absent: {spx}")
    return volflow.read(spx), dict(size=(1024, 1024), method="reference")


def test_ctrl_c_stops_a_long_render_cleanly():
    mesh, args = long_render_args()
    renderer = volflow.Renderer(mesh, **args)
    threading.Timer(0.3, _thread.interrupt_main).start()
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        renderer.render()
    stopped = time.monotonic() - start
    # The full frame takes several seconds; the cancelled one ends soon after the interrupt.
    assert stopped < 3.0, stopped
    # The renderer still works afterwards.
    assert renderer.render(size=(32, 32))[..., 3].max() > 0.1


def test_the_gil_is_released_while_rendering():
    mesh, args = long_render_args()
    renderer = volflow.Renderer(mesh, size=(512, 512), method="reference")
    ticks = 0
    done = threading.Event()

    def render():
        renderer.render()
        done.set()

    worker = threading.Thread(target=render)
    worker.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    worker.join()
    # Python code ran while the render did (with the GIL held it could not have).
    assert ticks > 10
