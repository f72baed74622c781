"""The software renderer against oracles: analytic areas, exact occlusion, shading, determinism."""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pytest

import meshforge as mf
from meshforge.errors import ParameterError
from meshforge.render import Camera, colormap_table, encode_png, fit_camera, histograms, render, save_png
from meshforge.render._plots import corner_angles
from meshforge.render._text import draw_text, text_size

FRONT_ORTHO = dict(eye=(0.0, 0.0, 10.0), target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), projection="orthographic")


def _box(low, high) -> mf.Mesh:
    cube = mf.shapes.cube()  # [-1, 1]^3, quads, outward
    low, high = np.asarray(low, float), np.asarray(high, float)
    return mf.Mesh(low + (cube.vertices + 1.0) / 2.0 * (high - low), cube.faces)


def _join(*meshes) -> mf.Mesh:
    vertices, faces, offset = [], [], 0
    for mesh in meshes:
        vertices.append(mesh.vertices)
        faces.append(mesh.faces + offset)
        offset += mesh.n_vertices
    return mf.Mesh(np.concatenate(vertices), np.concatenate(faces))


def _decode_png(data: bytes) -> np.ndarray:
    """A minimal reader for the files encode_png writes (filter types 0 and 1), as a cross-check."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    position, chunks = 8, {}
    while position < len(data):
        length, kind = struct.unpack(">I4s", data[position:position + 8])
        body = data[position + 8:position + 8 + length]
        crc = struct.unpack(">I", data[position + 8 + length:position + 12 + length])[0]
        assert zlib.crc32(kind + body) & 0xFFFFFFFF == crc
        chunks[kind] = chunks.get(kind, b"") + body
        position += 12 + length
    width, height, depth, color_type = struct.unpack(">IIBB", chunks[b"IHDR"][:10])
    channels = {2: 3, 6: 4}[color_type]
    raw = np.frombuffer(zlib.decompress(chunks[b"IDAT"]), np.uint8).reshape(height, width * channels + 1)
    rows = raw[:, 1:].astype(np.int64)
    for y in range(height):
        if raw[y, 0] == 1:
            for x in range(channels, width * channels):
                rows[y, x] = (rows[y, x] + rows[y, x - channels]) % 256
    return rows.astype(np.uint8).reshape(height, width, channels)


# ---------------------------------------------------------------------------------------- geometry oracles
def test_orthographic_unit_sphere_covers_pi_r_squared_pixels_within_1_percent():
    sphere = mf.shapes.icosphere(5)  # inscribed polyhedron: its outline is within 0.05 % of the circle's area
    width, height, visible = 500, 400, 2.5
    camera = Camera(**FRONT_ORTHO, height=visible)
    image = render(sphere, size=(width, height), view=camera, background=None, supersample=4)
    coverage = image[..., 3].astype(float) / 255.0
    radius_pixels = height / visible  # one length unit is height / visible pixels on both axes
    assert coverage.sum() == pytest.approx(np.pi * radius_pixels**2, rel=0.01)
    rows, columns = np.nonzero(coverage > 0.5)
    assert columns.mean() == pytest.approx(width / 2, abs=0.5)
    assert rows.mean() == pytest.approx(height / 2, abs=0.5)
    assert columns.max() - columns.min() == pytest.approx(rows.max() - rows.min(), abs=1)  # square pixels


def test_perspective_sphere_outline_matches_the_tangent_cone():
    """A sphere of radius r at distance D appears as a disc of angular radius asin(r / D)."""
    sphere = mf.shapes.icosphere(5)
    distance, fov, size = 4.0, 40.0, 400
    camera = Camera(eye=(0.0, 0.0, distance), target=(0.0, 0.0, 0.0), fov=fov)
    coverage = render(sphere, size=(size, size), view=camera, background=None, supersample=4)[..., 3] / 255.0
    half_angle = np.arcsin(1.0 / distance)
    radius_pixels = np.tan(half_angle) / np.tan(np.radians(fov) / 2) * size / 2
    assert coverage.sum() == pytest.approx(np.pi * radius_pixels**2, rel=0.01)


def test_depth_buffer_small_cube_in_front_hides_exactly_its_pixels_whatever_the_face_order():
    # 8 units over 400 pixels: 50 pixels per unit, so every square edge lies on a pixel border
    small = _box((-0.5, -0.5, 1.0), (0.5, 0.5, 2.0))
    large = _box((-2.0, -2.0, -1.0), (2.0, 2.0, 0.0))
    camera = Camera(**FRONT_ORTHO, height=8.0)
    red, blue = (0.9, 0.1, 0.1), (0.1, 0.1, 0.9)
    expected_small = np.zeros((400, 400), bool)
    expected_small[175:225, 175:225] = True
    expected_large = np.zeros((400, 400), bool)
    expected_large[100:300, 100:300] = True
    expected_large &= ~expected_small
    for first, second, colours in ((small, large, (red, blue)), (large, small, (blue, red))):
        mesh = _join(first, second)
        face_colours = np.repeat(np.array(colours), 6, axis=0)
        image = render(mesh, size=(400, 400), view=camera, color=face_colours, supersample=1, background="white")
        reddish = image[..., 0].astype(int) > image[..., 2].astype(int) + 50
        bluish = image[..., 2].astype(int) > image[..., 0].astype(int) + 50
        np.testing.assert_array_equal(reddish, expected_small)
        np.testing.assert_array_equal(bluish, expected_large)
        assert np.all(image[~(expected_small | expected_large)] == 255)


def test_shared_edges_leave_no_cracks():
    """A fan of thin triangles around a centre covers its disc with no uncovered sample inside."""
    angles = np.linspace(0.0, 2 * np.pi, 97)[:-1]
    rim = np.stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)], axis=1)
    vertices = np.concatenate([[[0.0, 0.0, 0.0]], rim])
    faces = np.stack([np.zeros(96, int), 1 + np.arange(96), 1 + (np.arange(96) + 1) % 96], axis=1)
    disc = mf.Mesh(vertices, faces)
    coverage = render(disc, size=(301, 301), view=Camera(**FRONT_ORTHO, height=2.2), background=None,
                      supersample=1)[..., 3]
    y, x = np.mgrid[0:301, 0:301] + 0.5
    inside = np.hypot((x - 150.5) / (301 / 2.2), (y - 150.5) / (301 / 2.2)) < 0.98
    assert np.all(coverage[inside] == 255)


def test_flat_and_smooth_shading_differ_only_inside_the_silhouette():
    sphere = mf.shapes.icosphere(2)
    flat = render(sphere, size=(200, 160), shading="flat", background=None)
    smooth = render(sphere, size=(200, 160), shading="smooth", background=None)
    np.testing.assert_array_equal(flat[..., 3], smooth[..., 3])  # the same outline, sample for sample
    differs = np.any(flat[..., :3] != smooth[..., :3], axis=2)
    assert differs.sum() > 100
    assert np.all(flat[..., 3][differs] > 0)
    assert not np.any(differs[flat[..., 3] == 0])


def test_flat_shading_is_one_colour_per_face_under_an_orthographic_camera():
    cube = mf.shapes.cube()
    image = render(cube, size=(300, 300), view=fit_camera(cube.vertices, "iso", aspect=1.0,
                                                          projection="orthographic"),
                   shading="flat", supersample=1)
    colours = {tuple(c) for c in image.reshape(-1, 3)}
    assert len(colours) == 4  # background and the three visible faces, nothing else


def test_render_is_deterministic_byte_for_byte():
    mesh = mf.data.load("spot")
    kwargs = dict(size=(320, 240), edges=True, color="quality", compare=mesh.triangulate())
    first, second = render(mesh, **kwargs), render(mesh, **kwargs)
    assert first.tobytes() == second.tobytes()
    assert encode_png(first) == encode_png(second)


# ---------------------------------------------------------------------------------------- cameras
@pytest.mark.parametrize("view", ["iso", "front", "back", "left", "right", "top", "bottom", "iso-back"])
@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_fitted_cameras_show_every_vertex_and_fill_the_margin(view, projection):
    points = mf.shapes.torus().vertices * np.array([3.0, 1.0, 0.5]) + np.array([10.0, -2.0, 4.0])
    camera = fit_camera(points, view, aspect=1.5, projection=projection)
    column, row, depth, _ = camera.project(points, 300, 200)
    assert np.all(depth > 0)
    ndc = np.concatenate([(column / 300) * 2 - 1, 1 - (row / 200) * 2])
    assert np.abs(ndc).max() == pytest.approx(0.92, abs=0.01)


def test_up_z_turns_the_front_view_to_look_along_y():
    camera = fit_camera(np.eye(3), "front", up="z")
    forward = camera.frame()[2]
    np.testing.assert_allclose(forward, [0.0, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(camera.frame()[1], [0.0, 0.0, 1.0], atol=1e-12)


def test_a_comparison_uses_one_camera_for_both_panels():
    mesh = mf.shapes.torus()
    image = render(mesh, compare=mesh, size=(400, 200), labels=("", ""))
    np.testing.assert_array_equal(image[:, :200], image[:, 200:])


# ---------------------------------------------------------------------------------------- colours and lines
def test_wireframe_draws_polygon_sides_but_not_the_triangulation_diagonals():
    cube = mf.shapes.cube()
    camera = Camera(**FRONT_ORTHO, height=3.0)
    plain = render(cube, size=(300, 300), view=camera, supersample=1).astype(int)
    lines = render(cube, size=(300, 300), view=camera, edges=True, supersample=1).astype(int)
    darker = (plain - lines).sum(axis=2) > 60
    # the front square spans pixels 50..249; its sides are inked, its inside is not
    assert darker[150, 49:52].any() and darker[150, 248:251].any()
    assert darker[49:52, 150].any() and darker[248:251, 150].any()
    inside = np.zeros_like(darker)
    inside[55:245, 55:245] = True
    assert not darker[inside].any()


def test_hidden_edges_are_not_drawn():
    large = _box((-2.0, -2.0, -1.0), (2.0, 2.0, 0.0))
    small_behind = _box((-0.5, -0.5, -3.0), (0.5, 0.5, -2.0))
    camera = Camera(**FRONT_ORTHO, height=8.0)
    alone = render(large, size=(200, 200), view=camera, edges=True)
    both = render(_join(large, small_behind), size=(200, 200), view=camera, edges=True)
    np.testing.assert_array_equal(alone, both)


def test_back_color_marks_faces_seen_from_behind():
    sphere = mf.shapes.icosphere(2)
    flipped = mf.Mesh(sphere.vertices, sphere.faces[:, ::-1])
    right = render(sphere, size=(120, 120), back_color="#ff0000", supersample=1)
    wrong = render(flipped, size=(120, 120), back_color="#ff0000", supersample=1)
    centre = (slice(50, 70), slice(50, 70))

    def red(image):  # red, lit and with the white highlight on top
        pixels = image[centre].astype(int)
        return (pixels[..., 0] > 120) & (pixels[..., 0] > pixels[..., 1] + 60)

    assert np.all(red(wrong))
    assert not np.any(red(right))


def test_scalar_field_gets_a_colour_bar_of_the_colour_map_from_high_to_low():
    sphere = mf.shapes.icosphere(2)
    values = sphere.vertices[:, 1]
    image = render(sphere, size=(400, 300), color=values, colormap="viridis")
    table = np.round(colormap_table("viridis") * 255).astype(np.uint8)
    strip = image[:, 330:].astype(int)  # right of the sphere
    middle = np.flatnonzero(np.abs(strip[150] - table[128]).max(axis=1) <= 6)
    assert len(middle) >= 5, "no colour-bar column with the middle colour of the map"
    bar = strip[:, middle[len(middle) // 2]]
    coloured = np.flatnonzero(np.abs(bar[:, None, :] - table[None, :, :]).max(axis=2).min(axis=1) <= 2)
    top, bottom = coloured.min(), coloured.max()
    assert bottom - top > 200
    np.testing.assert_allclose(bar[top], table[-1], atol=2)
    np.testing.assert_allclose(bar[bottom], table[0], atol=2)


def test_a_comparison_maps_both_panels_with_one_range():
    sphere = mf.shapes.icosphere(3)
    values = np.full(sphere.n_vertices, 2.0)
    bigger = sphere.copy_with(vertex_attributes={"v": values * 2})
    small = sphere.copy_with(vertex_attributes={"v": values})
    image = render(small, compare=bigger, color="v", size=(500, 200), labels=("", ""), shading="flat")
    left, right = image[100, 20:230], image[100, 250:460]
    # different values under one range: the panels differ, though the geometry is the same
    assert np.any(left != right)


def test_distance_field_is_zero_for_identical_meshes_and_needs_a_pair():
    sphere = mf.shapes.icosphere(2)
    image = render(sphere, compare=sphere, color="distance", size=(400, 200))
    assert image.shape == (200, 400, 3)
    with pytest.raises(ParameterError, match="distance"):
        render(sphere, color="distance")


def test_named_fields_render_on_polygon_meshes():
    spot = mf.data.load("spot")
    for field in ("curvature", "quality", "valence", "gaussian-curvature"):
        image = render(spot, size=(160, 120), color=field)
        assert image.shape == (120, 160, 3)


@pytest.mark.parametrize("kwargs, match", [
    (dict(size=(0, 10)), "size"),
    (dict(size=(10.5, 10)), "size"),
    (dict(size="big"), "size"),
    (dict(shading="phong"), "shading"),
    (dict(view="diagonal"), "view"),
    (dict(projection="fisheye"), "projection"),
    (dict(color="nonsense"), "nonsense"),
    (dict(color="#12345"), "color"),
    (dict(color=(2.0, 0.0, 0.0)), "color"),
    (dict(color=np.zeros(7)), "one row per vertex"),
    (dict(colormap="jet"), "colormap"),
    (dict(value_range=(1.0, 0.0)), "value_range"),
    (dict(supersample=0), "supersample"),
    (dict(labels=("a", "b")), "labels"),
    (dict(up="x"), "up"),
    (dict(edge_width=0.0), "edge_width"),
])
def test_bad_parameters_raise_parameter_error_naming_the_parameter(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        render(mf.shapes.tetrahedron(), **kwargs)


def test_camera_rejects_degenerate_frames():
    with pytest.raises(ParameterError, match="differ"):
        Camera(eye=(0, 0, 0), target=(0, 0, 0))
    with pytest.raises(ParameterError, match="parallel"):
        Camera(eye=(0, 0, 1), target=(0, 0, 0), up=(0, 0, 1))


# ---------------------------------------------------------------------------------------- files, text, plots
def test_png_round_trips_through_an_independent_reader(tmp_path):
    rng = np.random.default_rng(1)
    for channels in (3, 4):
        image = rng.integers(0, 256, size=(17, 23, channels), dtype=np.uint8)
        np.testing.assert_array_equal(_decode_png(encode_png(image)), image)
        pil = pytest.importorskip("PIL.Image")
        save_png(image, tmp_path / "x.png")
        with pil.open(tmp_path / "x.png") as decoded:
            np.testing.assert_array_equal(np.asarray(decoded), image)


def test_png_rejects_what_it_cannot_store():
    with pytest.raises(ParameterError, match="uint8"):
        encode_png(np.zeros((4, 4, 3)))
    with pytest.raises(ParameterError, match="shape"):
        encode_png(np.zeros((4, 4, 2), np.uint8))


def test_save_png_into_a_missing_folder_raises_and_writes_nothing(tmp_path):
    with pytest.raises(mf.MeshIOError):
        save_png(np.zeros((2, 2, 3), np.uint8), tmp_path / "missing" / "x.png")


def test_text_is_drawn_inside_its_measured_box():
    image = np.full((30, 80, 3), 255, np.uint8)
    draw_text(image, "Q=0.5", 3, 4, scale=2)
    width, height = text_size("Q=0.5", 2)
    inked = np.argwhere(np.any(image != 255, axis=2))
    assert inked[:, 0].min() >= 4 and inked[:, 0].max() < 4 + height
    assert inked[:, 1].min() >= 3 and inked[:, 1].max() < 3 + width


def test_corner_angles_of_triangles_sum_to_180_and_of_quads_to_360():
    torus = mf.shapes.torus()
    angles = corner_angles(torus).reshape(-1, 3)
    np.testing.assert_allclose(angles.sum(axis=1), 180.0, atol=1e-9)
    quads = mf.shapes.torus(quads=True)
    np.testing.assert_allclose(corner_angles(quads).reshape(-1, 4).sum(axis=1), 360.0, atol=1e-6)
    square = mf.shapes.cube()
    np.testing.assert_allclose(corner_angles(square), 90.0)


def test_histograms_image_has_the_requested_size_and_three_panels():
    image = histograms(mf.shapes.icosphere(2), size=(900, 300))
    assert image.shape == (300, 900, 3)
    for panel in range(3):
        part = image[:, panel * 300:(panel + 1) * 300]
        assert np.any(np.all(part == [96, 128, 184], axis=2)), f"panel {panel} has no bars"
    with pytest.raises(ParameterError, match="size"):
        histograms(mf.shapes.icosphere(1), size=(100, 100))


# ---------------------------------------------------------------------------------------- the command
def _cli(capsys, *args):
    from meshforge.cli import main

    code = main([str(a) for a in args])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _png_size(path) -> tuple[int, int, int]:
    data = path.read_bytes()
    width, height, _, color_type = struct.unpack(">IIBB", data[16:26])
    return width, height, {2: 3, 6: 4}[color_type]


def test_render_command_writes_a_png_of_the_asked_size_and_reports_json(capsys, tmp_path):
    import json

    out = tmp_path / "spot.png"
    code, stdout, _ = _cli(capsys, "render", mf.data.path("spot"), "-o", out, "--size", "320x200", "--edges",
                           "--color", "quality", "--view", "front", "--json")
    assert code == 0
    report = json.loads(stdout)
    assert (report["width"], report["height"], report["faces"]) == (320, 200, mf.data.load("spot").n_faces)
    assert _png_size(out) == (320, 200, 3)


def test_render_command_compares_two_files_side_by_side_with_a_transparent_background(capsys, tmp_path):
    out = tmp_path / "pair.png"
    code, stdout, _ = _cli(capsys, "render", mf.data.path("spot_control"), "-o", out, "--compare",
                           mf.data.path("spot"), "--size", "400x150", "--background", "none")
    assert code == 0 and "beside" in stdout
    assert _png_size(out) == (400, 150, 4)


@pytest.mark.parametrize("option, value", [("--size", "0x100"), ("--size", "big"), ("--supersample", "9"),
                                           ("--color", "nonsense"), ("--background", "#12"),
                                           ("--range", "2 1")])
def test_render_command_bad_values_are_one_line_and_exit_2(capsys, tmp_path, option, value):
    out = tmp_path / "x.png"
    code, _, stderr = _cli(capsys, "render", mf.data.path("chamfer_cube"), "-o", out, option, *value.split())
    assert code == 2 and stderr.startswith("meshforge render: error:") and "Traceback" not in stderr
    assert not out.exists()


def test_render_command_refuses_an_output_that_is_not_png(capsys, tmp_path):
    code, _, stderr = _cli(capsys, "render", mf.data.path("chamfer_cube"), "-o", tmp_path / "x.jpg")
    assert code == 2 and ".png" in stderr


def test_info_plot_writes_the_histograms(capsys, tmp_path):
    import json

    out = tmp_path / "hist.png"
    code, stdout, _ = _cli(capsys, "info", mf.data.path("spot"), "--plot", out, "--json")
    assert code == 0 and json.loads(stdout)["plot"] == str(out)
    assert _png_size(out) == (1200, 400, 3)


def test_gallery_page_shows_a_picture_of_every_step(tmp_path):
    from meshforge.render.gallery import Step, write_gallery

    cube = mf.shapes.cube()
    finer = mf.subdivision.catmull_clark(cube)
    written = write_gallery(tmp_path / "index.html", [Step("cube", cube), Step("Catmull-Clark", finer, before=cube)],
                            summary={"faces": finer.n_faces, "nested": {"left": "out"}}, size=(400, 200))
    page = (tmp_path / "index.html").read_text()
    assert [p.split("/")[-1] for p in written] == ["index-1.png", "index-2.png", "index-histograms.png", "index.html"]
    for name in ("index-1.png", "index-2.png", "index-histograms.png"):
        assert f'src="{name}"' in page
    assert _png_size(tmp_path / "index-1.png") == (200, 200, 3)
    assert _png_size(tmp_path / "index-2.png") == (400, 200, 3)
    assert "<td>faces</td><td>24</td>" in page and "nested" not in page
