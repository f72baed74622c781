"""The viewer: its buffers and server (in Python), its JavaScript (node) and the page in a real browser.

Browser tests run headless Chromium through Selenium; they skip when Chromium, ChromeDriver or
Selenium are missing, except under CI (CI=true), where ``.ci/run`` installs Chromium and a
missing browser is a failure.  Every server and browser a test starts is stopped by the test.
"""

from __future__ import annotations

import http.client
import io
import json
import os
import shutil
import socket
import subprocess
from importlib import resources

import numpy as np
import pytest

import meshforge as mf
from meshforge import viewer
from meshforge.errors import ParameterError
from meshforge.render import Camera, fit_camera, render
from meshforge.render.surface import edge_mask
from meshforge.viewer import TEXTURE_WIDTH, Scene
from meshforge.viewer import browser as chromium

PAGE_SIZE = (640, 480)


def _get(server, path, host=None):
    connection = http.client.HTTPConnection("127.0.0.1", server.port, timeout=30)
    try:
        connection.request("GET", path, headers={"Host": host} if host else {})
        response = connection.getresponse()
        return response.status, response.read(), response.getheader("Content-Type")
    finally:
        connection.close()


# ---------------------------------------------------------------------------------------- buffers
def test_geometry_buffers_hold_the_mesh_in_whole_texture_rows():
    spot = mf.data.load("spot")
    scene = Scene([spot])
    positions = np.frombuffer(scene.geometry(0, "positions"), "<f4").reshape(-1, 3)
    triangles = np.frombuffer(scene.geometry(0, "triangles"), "<u4").reshape(-1, 4)
    normals = np.frombuffer(scene.geometry(0, "normals"), np.int8).reshape(-1, 3)
    triangulated = spot.triangulate()
    for rows in (positions, triangles, normals):
        assert len(rows) % TEXTURE_WIDTH == 0
    np.testing.assert_allclose(positions[:spot.n_vertices] + scene.origin, spot.vertices, atol=1e-6)
    assert not positions[spot.n_vertices:].any()
    np.testing.assert_array_equal(triangles[:triangulated.n_faces, :3], triangulated.faces)
    # the wireframe bits are the software renderer's: quads show 4 of their 6 triangle sides
    np.testing.assert_array_equal(triangles[:triangulated.n_faces, 3],
                                  edge_mask(spot, triangulated, triangulated.faces))
    assert np.bitwise_count(triangles[:triangulated.n_faces, 3].astype(np.uint8)).sum() == 4 * spot.n_faces
    lengths = np.linalg.norm(normals[:spot.n_vertices].astype(float), axis=1)
    assert np.all(np.abs(lengths - 127) < 2)
    assert scene.meta()["meshes"][0]["buffers"]["positions"] == len(scene.geometry(0, "positions"))


def test_fields_share_one_range_across_before_and_after():
    sphere = mf.shapes.icosphere(3)
    bigger = mf.Mesh(sphere.vertices * 2.0, sphere.faces)
    scene = Scene([sphere, bigger])
    assert "distance" in scene.field_names()
    field = scene.field("curvature")
    before, after = (np.frombuffer(b, "<f4")[:sphere.n_vertices] for b in field["buffers"])
    np.testing.assert_allclose(before, 1.0, rtol=0.05)  # H = 1/R
    np.testing.assert_allclose(after, 0.5, rtol=0.05)
    low, high = field["range"]
    assert low == -high and high == pytest.approx(1.0, rel=0.05)  # symmetric, covering both meshes
    distance = scene.field("distance")
    np.testing.assert_allclose(np.frombuffer(distance["buffers"][0], "<f4")[:sphere.n_vertices], 1.0, rtol=0.02)


def test_a_single_mesh_offers_no_distance_and_labels_must_match():
    assert "distance" not in Scene([mf.shapes.cube()]).field_names()
    with pytest.raises(ParameterError, match="labels"):
        Scene([mf.shapes.cube(), mf.shapes.cube()], ["only one"])
    with pytest.raises(ParameterError, match="view"):
        Scene([mf.shapes.cube()], view="sideways")


def test_static_page_is_self_contained_and_escapes_its_data():
    cube = mf.shapes.cube()
    page = viewer.static_html(cube, labels=["</script><b>x"])
    assert page.count("<script") == 2  # the data and the viewer, nothing fetched from elsewhere
    for remote in ("http://", "https://", "src=", "@import"):
        assert remote not in page.replace("http://www.w3.org", "")
    start = page.index('id="meshforge-data">') + len('id="meshforge-data">')
    data = json.loads(page[start:page.index("</script>", start)])
    assert data["json"]["scene.json"]["meshes"][0]["label"] == "</script><b>x"
    assert {"mesh/0/positions", "mesh/0/normals", "mesh/0/triangles"} <= set(data["binary"])


def test_notebook_shows_the_viewer_for_small_meshes_and_a_render_above_the_limit():
    cube = mf.shapes.cube()
    assert viewer.notebook_html(cube).startswith("<iframe srcdoc=")
    picture = viewer.notebook_html(cube, face_limit=1)
    assert picture.startswith('<img src="data:image/png;base64,') and "&lt;Mesh" in picture


# ---------------------------------------------------------------------------------------- server
def test_server_listens_on_loopback_only_and_serves_every_route():
    spot = mf.data.load("spot")
    with viewer.serve(spot, spot.triangulate()) as server:
        assert server.url.startswith("http://127.0.0.1:")
        status, body, kind = _get(server, "/")
        assert status == 200 and kind.startswith("text/html") and b"meshforge viewer" in body
        status, body, _ = _get(server, "/scene.json")
        meta = json.loads(body)
        assert status == 200 and len(meta["meshes"]) == 2
        status, body, kind = _get(server, "/mesh/1/triangles")
        assert status == 200 and kind == "application/octet-stream"
        assert len(body) == meta["meshes"][1]["buffers"]["triangles"]
        status, body, _ = _get(server, "/info/0.json")
        assert json.loads(body)["faces"] == spot.n_faces
        status, body, _ = _get(server, "/field/quality.json")
        assert json.loads(body)["where"] == "face"
        assert _get(server, "/field/quality/1")[0] == 200
        assert _get(server, "/field/nonsense.json")[0] == 404
        assert _get(server, "/mesh/7/positions")[0] == 404
        assert _get(server, "/../../etc/passwd")[0] == 404
        assert _get(server, "/scene.json", host="attacker.example:80")[0] == 403  # DNS rebinding
        port = server.port
    with socket.socket() as probe:  # closed: the port is free again
        probe.bind(("127.0.0.1", port))


def test_serve_rejects_a_bad_port():
    with pytest.raises(ParameterError, match="port"):
        viewer.serve(mf.shapes.cube(), port=70000)


# ---------------------------------------------------------------------------------------- the page's JS
def test_page_javascript_unit_tests_pass_under_node(tmp_path):
    node = shutil.which("node")
    if node is None:
        if os.environ.get("CI"):
            pytest.fail("node is missing under CI")
        pytest.skip("node is not installed")
    points = mf.shapes.torus().vertices * np.array([3.0, 1.0, 0.5]) + np.array([10.0, -2.0, 4.0])
    cameras = []
    for view in ("iso", "front", "top", "bottom", "left", "iso-back"):
        for projection in ("perspective", "orthographic"):
            for up, aspect in (("y", 1.5), ("z", 0.75)):
                camera = fit_camera(points, view, aspect=aspect, up=up, projection=projection)
                cameras.append({"view": view, "up": up, "aspect": aspect, "projection": projection, "fov": 30.0,
                                "eye": camera.eye, "target": camera.target, "camera_up": camera.up,
                                "height": camera.height})
    projections = []
    for camera in (Camera(eye=(20, 5, 30), target=(10, -2, 4), fov=35.0),
                   Camera(eye=(20, 5, 30), target=(10, -2, 4), projection="orthographic", height=7.0)):
        column, row, depth, _ = camera.project(points, 320, 200)
        projections.append({"camera": camera.to_dict(), "width": 320, "height": 200,
                            "columns": column.tolist(), "rows": row.tolist(), "depths": depth.tolist()})
    numbers = [0.0, 1.0, -1.0, 0.5, 31.0613, -29.4999, 1234.5, 0.00012345, 1e-7, 2.5e9, 0.1, 99.95, 100.0]
    fixture = {"points": points.tolist(), "cameras": cameras, "projections": projections,
               "numbers": [[x, f"{x:.3g}"] for x in numbers]}
    (tmp_path / "fixture.json").write_text(json.dumps(fixture))
    script = resources.files("meshforge.viewer").joinpath("viewer.js")
    test_file = os.path.join(os.path.dirname(__file__), "js", "viewer.test.js")
    result = subprocess.run([node, "--test", test_file], capture_output=True, text=True, timeout=120,
                            env={**os.environ, "MESHFORGE_VIEWER_JS": str(script),
                                 "MESHFORGE_VIEWER_FIXTURE": str(tmp_path / "fixture.json")})
    assert result.returncode == 0, result.stdout + result.stderr
    assert "# fail 0" in result.stdout and "# skipped 0" in result.stdout


# ---------------------------------------------------------------------------------------- a real browser
@pytest.fixture(scope="module")
def browser():
    if not chromium.available():
        if os.environ.get("CI"):
            pytest.fail("Chromium, ChromeDriver or Selenium is missing under CI (.ci/run installs them)")
        pytest.skip("headless Chromium, ChromeDriver or Selenium is not installed")
    window = chromium.Browser(size=PAGE_SIZE)
    try:
        yield window
    finally:
        window.close()


def _image(png: bytes) -> np.ndarray:
    from PIL import Image

    with Image.open(io.BytesIO(png)) as picture:
        return np.asarray(picture.convert("RGB"))


def _mask(picture: np.ndarray) -> np.ndarray:
    return np.abs(picture.astype(int) - 255).max(axis=2) > 40


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max((a | b).sum(), 1))


def _errors(window) -> list:
    return [entry for entry in window.console() if entry["level"] == "SEVERE"]


def test_served_page_draws_the_silhouette_of_the_software_render(browser):
    spot = mf.data.load("spot")
    after = mf.subdivision.catmull_clark(spot)
    with viewer.serve(spot, after) as server:
        browser.console()
        browser.open(server.url + "?ui=0")
        picture = _image(browser.screenshot())
        assert picture.shape[:2] == PAGE_SIZE[::-1]
        expected = render(spot, size=PAGE_SIZE, background=None)[..., 3] > 127
        assert _iou(_mask(picture), expected) >= 0.9
        assert _errors(browser) == []


def test_toggle_and_controls_change_the_picture_without_console_errors(browser):
    sphere = mf.shapes.icosphere(3)
    squashed = mf.Mesh(sphere.vertices * np.array([1.0, 0.4, 1.0]), sphere.faces)
    with viewer.serve(sphere, squashed) as server:
        browser.console()
        browser.open(server.url)
        before = _image(browser.screenshot())
        browser.driver.find_element("id", "mf-toggle").click()
        browser.wait_frame()
        toggled = _image(browser.screenshot())
        assert browser.run("return window.meshforge.viewer.state.current") == 1
        changed = np.any(before != toggled, axis=2)
        assert changed.sum() > 2000  # the squashed sphere, not just the button's caption
        browser.driver.find_element("id", "mf-side").click()
        browser.wait_frame()
        side = _image(browser.screenshot())
        left, right = _mask(side[:, :PAGE_SIZE[0] // 2]), _mask(side[:, PAGE_SIZE[0] // 2:])
        assert left.sum() > 1000 and right.sum() > 1000
        from selenium.webdriver.support.ui import Select

        Select(browser.driver.find_element("id", "mf-field")).select_by_value("curvature")
        browser.driver.execute_async_script(
            "const done = arguments[0]; const wait = () => window.meshforge.viewer.fields.curvature ? done()"
            " : setTimeout(wait, 50); wait();")
        browser.driver.find_element("id", "mf-edges").click()
        browser.wait_frame()
        coloured = _image(browser.screenshot())
        assert np.any(coloured != side)
        assert browser.run("return document.getElementById('mf-bar').hidden") is False
        assert _errors(browser) == []


def test_static_page_works_from_a_file_url(browser, tmp_path):
    spot = mf.data.load("spot")
    path = tmp_path / "spot.html"
    viewer.write_html(path, spot, fields=False)
    browser.console()
    browser.open(path.as_uri() + "?ui=0")
    expected = render(spot, size=PAGE_SIZE, background=None)[..., 3] > 127
    assert _iou(_mask(_image(browser.screenshot())), expected) >= 0.9
    assert _errors(browser) == []


def test_page_camera_matches_the_python_fit_in_the_browser(browser, tmp_path):
    torus = mf.shapes.torus()
    path = tmp_path / "torus.html"
    viewer.write_html(path, torus, fields=False, view="front", projection="orthographic")
    browser.open(path.as_uri() + "?ui=0")
    camera = browser.run("return window.meshforge.viewer.camera")
    scene = Scene([torus])
    expected = fit_camera(torus.vertices - scene.origin, "front", aspect=PAGE_SIZE[0] / PAGE_SIZE[1],
                          projection="orthographic")
    np.testing.assert_allclose(camera["eye"], expected.eye, rtol=1e-6, atol=1e-6)
    assert camera["height"] == pytest.approx(expected.height, rel=1e-6)


def test_viewer_load_time_for_a_million_faces_is_reported(browser, record_property, capsys):
    """Measured, not asserted: milliseconds from navigation to the first frame of a 1M-face torus."""
    big = mf.shapes.torus(n_major=1000, n_minor=500)  # 1,000,000 triangles
    with viewer.serve(big) as server:
        for name in ("positions", "normals", "triangles"):
            server.scene.geometry(0, name)  # built before the clock starts: the page's own time
        timings = browser.open(server.url + "?ui=0", timeout=300)
        assert _errors(browser) == []
    record_property("viewer_first_frame_ms_1M_faces", timings["firstFrameMs"])
    with capsys.disabled():
        print(f"\nviewer, 1,000,000 faces, ms after navigation: buffers fetched {timings['dataMs']:.0f}, "
              f"textures uploaded {timings['uploadMs']:.0f}, first frame {timings['firstFrameMs']:.0f}")


# ---------------------------------------------------------------------------------------- the command
def test_view_command_writes_a_static_page(capsys, tmp_path):
    from meshforge.cli import main

    out = tmp_path / "pair.html"
    code = main(["view", str(mf.data.path("spot_control")), str(mf.data.path("spot")), "--static", str(out),
                 "--no-fields", "--json"])
    report = json.loads(capsys.readouterr().out)
    assert code == 0 and report["bytes"] == out.stat().st_size
    text = out.read_text()
    assert "spot_control_mesh.obj" in text and "spot_quadrangulated.obj" in text


def test_view_command_serves_on_loopback_until_stopped(tmp_path):
    import sys

    process = subprocess.Popen([sys.executable, "-m", "meshforge", "view", str(mf.data.path("chamfer_cube")),
                                "--json"], stdout=subprocess.PIPE, text=True)
    try:
        lines = []
        while not lines or lines[-1].strip() != "}":
            lines.append(process.stdout.readline())
            assert lines[-1], "the command ended before printing its address"
        url = json.loads("".join(lines))["url"]
        assert url.startswith("http://127.0.0.1:")
        host, port = url[len("http://"):].rstrip("/").split(":")
        connection = http.client.HTTPConnection(host, int(port), timeout=30)
        connection.request("GET", "/scene.json")
        meta = json.loads(connection.getresponse().read())
        connection.close()
        assert meta["meshes"][0]["faces"] == mf.data.load("chamfer_cube").n_faces
    finally:
        process.terminate()
        process.wait(timeout=30)
        process.stdout.close()


@pytest.mark.parametrize("args, match", [(["--port", "70000"], "port"), (["-o", "x.txt"], "html")])
def test_view_command_bad_values_are_one_line_and_exit_2(capsys, args, match):
    from meshforge.cli import main

    code = main(["view", str(mf.data.path("chamfer_cube")), *args])
    stderr = capsys.readouterr().err
    assert code == 2 and stderr.startswith("meshforge view: error:") and match in stderr


def test_a_mesh_shows_itself_in_a_notebook():
    assert mf.shapes.cube()._repr_html_().startswith("<iframe srcdoc=")
