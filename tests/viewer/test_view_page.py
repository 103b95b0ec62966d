"""``kinskel view`` in a real browser (Debian's chromium, driven by selenium through
chromedriver, WebGL by SwiftShader), and its server's security."""
import http.client
import json
import os
import shutil
import tempfile
import threading
import time
from io import BytesIO
from pathlib import Path

import numpy as np
import pytest

from kinskel_usd.cli.main import main
from usdcheck import assert_valid_usdskel

CHROMIUM, DRIVER = shutil.which("chromium"), shutil.which("chromedriver")
#: Where the page's screenshot is kept (samples/kinskel_view.png in the README is one).
ARTEFACTS = Path(os.environ.get("KINSKEL_ARTEFACTS", Path(tempfile.gettempdir()) / "kinskel-artefacts"))


def _need_browser():
    if not (CHROMIUM and DRIVER):
        if os.environ.get("KINSKEL_REQUIRE_BROWSER"):
            pytest.fail("chromium and chromedriver are missing: .ci/run installs them")
        pytest.skip("chromium and chromedriver are not installed (apt install chromium chromium-driver)")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("view")
    assert main(["--quiet", "demo", "-o", str(folder / "demo")]) == 0
    return folder / "demo" / "demo.usda", folder / "demo" / "humanoid.usda"


def _serve(path):
    from kinskel_usd.viewer.server import make_server

    server, url = make_server(path, port=0)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, url


@pytest.fixture(scope="module")
def browser():
    _need_browser()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--use-angle=swiftshader",
                 "--enable-unsafe-swiftshader", "--window-size=1100,800", "--disable-gpu-sandbox"):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service(DRIVER), options=options)
    yield driver
    driver.quit()


def _state(driver, timeout=60):
    end = time.time() + timeout
    while time.time() < end:
        state = driver.execute_script("return window.kinskel && window.kinskel.state()")
        if state and json.loads(state)["drawn"]:
            return json.loads(state)
        time.sleep(0.2)
    raise AssertionError("the page never drew: " + str(driver.get_log("browser")))


def test_the_page_draws_the_demo_and_plays_it(browser, files):
    from matplotlib.image import imread
    from pxr import Usd

    from kinskel_usd.usd.scene import scene_of

    demo, _ = files
    server, url = _serve(demo)
    try:
        browser.get(url)
        state = _state(browser)
        expected = scene_of(Usd.Stage.Open(str(demo)))
        height = np.ptp(np.array(expected["points"])[:, 1])
        assert set(state["joints"]) == set(expected["joints"]) and len(state["joints"]) == 19
        for name, rows in zip(expected["joints"], expected["bind"]):
            assert np.linalg.norm(np.array(state["joints"][name]) - np.array(rows)[:3, 3]) <= 1e-4 * height
        assert set(state["markers"]) == set(expected["markers"])
        assert state["parents"]["LeftLeg"] == "LeftUpLeg" and state["parents"]["Hips"] is None
        assert state["frames"] == len(expected["frames"]) > 1
        first = state["frame"]
        time.sleep(1.0)
        assert _state(browser)["frame"] != first  # an animated file opens playing
        png = browser.get_screenshot_as_png()
        ARTEFACTS.mkdir(parents=True, exist_ok=True)
        (ARTEFACTS / "kinskel_view.png").write_bytes(png)
        pixels = imread(BytesIO(png))[..., :3]
        assert pixels.std() > 0.03  # not a blank canvas
    finally:
        server.shutdown()


def test_click_a_marker_rig_and_save(browser, files, tmp_path):
    from pxr import Usd
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    from kinskel_usd.usd.read import read_markers

    _, humanoid = files
    folder = tmp_path / "asset"
    folder.mkdir()
    asset = folder / "humanoid.usda"
    shutil.copy(humanoid, asset)
    before = asset.read_bytes()
    server, url = _serve(asset)
    try:
        browser.get(url)
        _state(browser)
        assert main(["--quiet", "rig", str(asset), "-o", str(tmp_path / "ref.usda"), "--report",
                     str(tmp_path / "ref.json")]) == 0
        canvas = browser.find_element(By.TAG_NAME, "canvas")
        stage = Usd.Stage.Open(str(asset))
        marked = read_markers(stage)
        knee = marked.positions[marked.names.index("LeftLeg")]
        target = knee + np.array([0.0, 0.03, 0.0])  # 3 cm up the thigh's front
        from kinskel_usd.usd.read import read_mesh

        mesh, _ = read_mesh(stage.GetPrimAtPath("/Humanoid/Body"))
        front = mesh.points[np.argmin(np.linalg.norm(mesh.points - target, axis=1))]
        browser.execute_script("window.kinskel.pick('LeftLeg')")
        x, y = browser.execute_script("return window.kinskel.project(arguments[0])", front.tolist())
        rect = canvas.rect
        ActionChains(browser).move_to_element_with_offset(
            canvas, int(round(x - rect["x"] - rect["width"] / 2)),
            int(round(y - rect["y"] - rect["height"] / 2))).click().perform()
        placed = np.array(_state(browser)["markers"]["LeftLeg"])
        height = np.ptp(mesh.points[:, 1])
        assert np.linalg.norm(placed - front) <= 0.01 * height, (placed, front)
        browser.find_element(By.ID, "rig").click()
        end = time.time() + 60
        while time.time() < end and not _state(browser)["joints"]:
            time.sleep(0.3)
        joints = _state(browser)["joints"]
        reference = {j["name"]: np.array(j["position"])
                     for j in json.loads((tmp_path / "ref.json").read_text())["joints"]}
        assert len(joints) == 19
        assert np.linalg.norm(np.array(joints["LeftLeg"]) - reference["LeftLeg"]) > 0.005 * height
        assert np.linalg.norm(np.array(joints["RightLeg"]) - reference["RightLeg"]) < 1e-4 * height
        name = browser.find_element(By.ID, "name")
        name.clear()
        name.send_keys("saved.usda")
        browser.find_element(By.ID, "save").click()
        end = time.time() + 30
        while time.time() < end and not (folder / "saved.usda").exists():
            time.sleep(0.2)
        assert_valid_usdskel(folder / "saved.usda")
        saved = read_markers(Usd.Stage.Open(str(folder / "saved.usda")))
        assert np.linalg.norm(saved.positions[saved.names.index("LeftLeg")] - placed) < 1e-6 * height
        name.clear()
        name.send_keys("changes.usda")
        browser.find_element(By.ID, "as-layer").click()
        browser.find_element(By.ID, "save").click()
        end = time.time() + 30
        while time.time() < end and not (folder / "changes.usda").exists():
            time.sleep(0.2)
        layer = (folder / "changes.usda").read_text()
        assert "@./humanoid.usda@" in layer and len(layer) < len(before) * 2
        assert_valid_usdskel(folder / "changes.usda")
        assert asset.read_bytes() == before
    finally:
        server.shutdown()


def _get(url, path, headers=None):
    from urllib.parse import urlparse

    parts = urlparse(url)
    connection = http.client.HTTPConnection(parts.hostname, parts.port, timeout=30)
    connection.request("GET", path, headers=headers or {})
    response = connection.getresponse()
    return response.status, response.read()


def test_the_server_lets_in_only_its_token_and_its_folder(files, tmp_path):
    demo, _ = files
    folder = tmp_path / "served"
    folder.mkdir()
    asset = folder / "demo.usda"
    shutil.copy(demo, asset)
    (folder / "out").symlink_to("/etc")
    server, url = _serve(asset)
    try:
        assert server.server_address[0] == "127.0.0.1"
        token = url.split("token=")[1]
        assert _get(url, "/api/scene")[0] == 403
        assert _get(url, "/?token=wrong")[0] == 403
        assert _get(url, f"/files/demo.usda?token={token}")[0] == 200
        for path in ("/files/../demo.usda", "/files/%2e%2e/%2e%2e/etc/passwd", "/files//etc/passwd",
                     "/files/out/hostname"):
            assert _get(url, f"{path}?token={token}")[0] == 404, path
        connection = http.client.HTTPConnection("127.0.0.1", server.server_address[1], timeout=30)
        connection.request("POST", f"/api/rig?token={token}", body=b"{not json",
                           headers={"Content-Type": "application/json"})
        response = connection.getresponse()
        assert response.status == 400 and "error" in json.loads(response.read())
        connection.request("POST", f"/api/save?token={token}", body=json.dumps({"name": "demo.usda"}),
                           headers={"Content-Type": "application/json"})
        response = connection.getresponse()
        assert response.status == 400 and b"opened file" in response.read()
        connection.request("POST", f"/api/rig?token={token}", body=b"x" * 16,
                           headers={"Content-Length": str(64 << 20)})
        assert connection.getresponse().status == 413
        assert _get(url, f"/api/scene?token={token}")[0] == 200  # still serving
    finally:
        server.shutdown()


def _asset_with_a_clip(files, tmp_path):
    """The demo's unrigged humanoid in a folder of its own, with the walk beside it."""
    demo, humanoid = files
    folder = tmp_path / "asset"
    folder.mkdir()
    shutil.copy(humanoid, folder / "humanoid.usda")
    shutil.copy(demo.parent / "walk.bvh", folder / "walk.bvh")
    return folder / "humanoid.usda"


def test_drag_and_propose_a_deleted_marker_rig_and_retarget_a_clip_from_the_folder(browser, files,
                                                                                  tmp_path):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    server, url = _serve(_asset_with_a_clip(files, tmp_path))
    try:
        browser.get(url)
        before = _state(browser)["markers"]["LeftLeg"]
        canvas = browser.find_element(By.TAG_NAME, "canvas")
        x, y = browser.execute_script("return window.kinskel.project(arguments[0])", before)
        rect = canvas.rect
        ActionChains(browser).move_to_element_with_offset(
            canvas, int(round(x - rect["x"] - rect["width"] / 2)),
            int(round(y - rect["y"] - rect["height"] / 2))).click_and_hold().move_by_offset(
            0, -12).move_by_offset(0, -12).release().perform()
        moved = _state(browser)["markers"]["LeftLeg"]
        assert moved[1] > before[1] + 0.01  # dragged up the thigh, on its surface
        browser.execute_script("window.kinskel.pick('LeftLeg')")
        browser.find_element(By.ID, "delete").click()
        assert "LeftLeg" not in _state(browser)["markers"]
        browser.find_element(By.ID, "propose").click()
        end = time.time() + 60
        while time.time() < end and "LeftLeg" not in _state(browser)["markers"]:
            time.sleep(0.3)
        assert "LeftLeg" in _state(browser)["markers"]
        assert "(proposed)" in browser.find_element(By.ID, "markers").text
        browser.find_element(By.ID, "rig").click()
        while time.time() < end and not _state(browser)["joints"]:
            time.sleep(0.3)
        assert len(_state(browser)["joints"]) == 19
        browser.find_element(By.ID, "retarget").click()  # walk.bvh, the folder's only clip
        while time.time() < end and _state(browser)["frames"] < 2:
            time.sleep(0.3)
        assert _state(browser)["frames"] > 100
    finally:
        server.shutdown()


def test_a_bad_upload_gets_a_message_in_the_page_and_the_server_keeps_serving(browser, files,
                                                                               tmp_path):
    from selenium.webdriver.common.by import By

    asset = _asset_with_a_clip(files, tmp_path)
    uploads = tmp_path / "uploads"
    uploads.mkdir()
    broken = uploads / "broken.bvh"
    broken.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")  # cut off mid-hierarchy
    not_bvh = uploads / "notes.bvh"
    not_bvh.write_bytes(b"\x89PNG\r\n\x1a\n not a motion at all")
    server, url = _serve(asset)
    try:
        browser.get(url)
        _state(browser)
        message = browser.find_element(By.ID, "message")
        for bad in (broken, not_bvh):
            browser.execute_script("document.getElementById('message').textContent = ''")
            browser.find_element(By.ID, "upload").send_keys(str(bad))
            browser.find_element(By.ID, "retarget").click()
            end = time.time() + 30
            while time.time() < end and not message.text:
                time.sleep(0.2)
            text = message.text
            assert bad.name in text and "\n" not in text.strip(), text  # one line, naming it
            assert _state(browser)["frames"] <= 1  # nothing was put on the body
        # the server still serves: the folder's own clip retargets from the same page
        browser.execute_script("document.getElementById('upload').value = ''")
        browser.find_element(By.ID, "rig").click()
        end = time.time() + 60
        while time.time() < end and not _state(browser)["joints"]:
            time.sleep(0.3)
        browser.find_element(By.ID, "retarget").click()
        while time.time() < end and _state(browser)["frames"] < 2:
            time.sleep(0.3)
        assert _state(browser)["frames"] > 100
    finally:
        server.shutdown()


def test_the_page_opens_a_usdskel_file_kinskel_did_not_write(browser, tmp_path):
    from pxr import Usd

    from foreign_usdskel import FRAMES, write_foreign_usdskel
    from kinskel_usd.usd.scene import scene_of

    path = write_foreign_usdskel(tmp_path / "foreign.usda")
    expected = scene_of(Usd.Stage.Open(str(path)))
    server, url = _serve(path)
    try:
        browser.get(url)
        state = _state(browser)
        size = np.ptp(np.array(expected["points"]), axis=0).max()
        assert state["parents"] == {"hip": None, "knee": "hip", "ankle": "knee"}
        assert state["frames"] == FRAMES and state["markers"] == {}
        assert state["meshes"] == 3  # the leg, its rigidly bound knee pad, the loose stand
        for name, rows in zip(expected["joints"], expected["bind"]):
            assert np.linalg.norm(np.array(state["joints"][name]) - np.array(rows)[:3, 3]) <= 1e-4 * size
        from selenium.webdriver.common.by import By

        browser.find_element(By.ID, "play").click()  # paused: the frame shown stays
        state = _state(browser)
        shown = np.array(expected["frames"][state["frame"]])
        for j, name in enumerate(expected["joints"]):
            assert np.linalg.norm(np.array(state["posed"][name]) - shown[j][:3, 3]) <= 1e-4 * size
    finally:
        server.shutdown()


def test_kinskel_view_prints_its_url_first_and_stops_cleanly_on_ctrl_c(files):
    import re
    import signal
    import subprocess
    import sys

    demo, _ = files
    process = subprocess.Popen([sys.executable, "-m", "kinskel_usd", "view", str(demo), "--port", "0",
                                "--no-browser"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    try:
        first = process.stdout.readline().strip()
        match = re.fullmatch(r"kinskel view: (http://127\.0\.0\.1:\d+/\?token=[\w-]+)", first)
        assert match, first
        url = match.group(1)
        assert _get(url, "/?token=" + url.split("token=")[1])[0] == 200
        assert _get(url, "/")[0] == 403
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=30) == 0
        assert "Traceback" not in process.stderr.read()
    finally:
        process.kill()


def test_the_scene_goes_to_the_page_as_packed_arrays(files):
    """A scan's points, triangles and weights travel as their float32 / uint32 bytes (a
    third over in base64) instead of JSON lists: the 214k scan's scene 38.7 -> 19.4 MB, made
    and written in 0.22 s instead of 2.0; the page drew it after 1.7-3.8 s instead of
    5.5-6.1 s."""
    import base64

    from pxr import Usd

    from kinskel_usd.usd.scene import scene_of
    from kinskel_usd.viewer.server import packed

    scene = scene_of(Usd.Stage.Open(str(files[0])))
    sent = json.loads(json.dumps(scene, default=packed))
    for key, kind in (("points", "f4"), ("triangles", "u4"), ("indices", "u4"), ("weights", "f4")):
        value = sent[key]
        assert value["packed"] == kind and value["shape"] == list(scene[key].shape)
        back = np.frombuffer(base64.b64decode(value["data"]), dtype="<" + kind).reshape(value["shape"])
        assert np.array_equal(back, scene[key]), key
    assert sent["joints"] == scene["joints"] and sent["bind"] == scene["bind"]
    with pytest.raises(TypeError, match="cannot send a set"):
        json.dumps({"bad": {1}}, default=packed)
