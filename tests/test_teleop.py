"""benchsuite teleop in a real browser: headless Chromium (Debian's, driven by Selenium and
Debian's chromedriver) opens the page, holds the takeover key while steering, reloads the
page, presses pause and resume and sends malformed messages; the run's record must hold what
was pressed, and `human judge` and `human fit` read its dataset. With --camera the page shows
rendered frames and the steps keep their rate. The browser tests skip when Chromium is not
installed (CI installs it: .ci/run), the camera's when nothing renders (CI renders).
BENCHSUITE_SCREENSHOT=1 saves the page with the camera, in the person's control, to
docs/teleop.png."""

import importlib.util
import json
import logging
import os
import shutil
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from conftest import flat, run_cli

from benchsuite.algorithms import validate_algorithm
from benchsuite.budget import Budget
from benchsuite.datasets.fit import fit
from benchsuite.datasets.judge import judge
from benchsuite.datasets.store import read_dataset
from benchsuite.files import read_curve
from benchsuite.humans import make_human
from benchsuite.records import read_summary
from benchsuite.registry import TASKS
from benchsuite.teleop.bridge import Bridge
from benchsuite.teleop.camera import Snapshot, simulator
from benchsuite.teleop.messages import Command, Control, RejectedMessage, parse
from benchsuite.teleop.person import RemotePerson, RemotePersonConfig
from benchsuite.teleop.server import PageServer
from benchsuite.video import find_backend

CHROMIUM, DRIVER = shutil.which("chromium"), shutil.which("chromedriver")
SELENIUM = importlib.util.find_spec("selenium") is not None
RATE = 50.0
HOLD_S = 1.0
PRESSED = [1.0, 0.0, 0.0, -1.0]  # D held (+x), gripper open
CAMERA_RATE = 20.0
needs_browser = pytest.mark.skipif(
    not (CHROMIUM and DRIVER and SELENIUM),
    reason="no chromium, chromedriver or selenium (apt-get install chromium chromium-driver; "
    "pip install -e '.[test]')",
)
needs_rendering = pytest.mark.skipif(
    os.environ.get("MUJOCO_GL") is None
    and not os.environ.get("BENCHSUITE_REQUIRE_RENDERING")  # CI (.ci/run) fails instead
    and find_backend() is None,
    reason="no offscreen rendering backend here: install EGL (libegl1 libgl1-mesa-dri) or "
    "OSMesa (libosmesa6), as .ci/run does",
)


@pytest.mark.parametrize(
    "text",
    [
        "not json",
        "[1, 2]",
        '{"type": "command", "takeover": 1, "action": [0, 0, 0, 0]}',
        '{"type": "command", "takeover": true, "action": [NaN, 0, 0, 0]}',
        '{"type": "command", "takeover": true, "action": [Infinity, 0, 0, 0]}',
        '{"type": "command", "takeover": true, "action": [2, 0, 0, 0]}',
        '{"type": "command", "takeover": true, "action": [0, 0, 0]}',
        '{"type": "command", "takeover": true, "action": ["0", 0, 0, 0]}',
        '{"type": "command", "takeover": true, "action": [true, 0, 0, 0]}',
        '{"type": "command", "takeover": true, "action": [0, 0, 0, 0], "x": 1}',
        '{"type": "launch"}',
        '{"type": "pause", "now": true}',
        '{"type": "command", "takeover": true, "action": [' + "0," * 5000 + "0]}",
    ],
)
def test_malformed_messages_are_rejected(text):
    with pytest.raises(RejectedMessage):
        parse(text, 4)


def test_the_page_messages_parse():
    assert parse('{"type": "command", "takeover": true, "action": [1, 0, -0.5, 1]}', 4) == (
        Command(True, (1.0, 0.0, -0.5, 1.0))
    )
    assert parse('{"type": "pause"}', 4) == Control("pause")


def test_another_host_needs_the_token():
    server = PageServer(Bridge(4), host="0.0.0.0", port=0)
    address = server.start()
    try:
        assert address.token and f"token={address.token}" in address.url
        base = f"http://127.0.0.1:{address.port}/"
        with pytest.raises(urllib.error.HTTPError) as refused:
            urllib.request.urlopen(base, timeout=5)
        assert refused.value.code == 403
        with pytest.raises(urllib.error.HTTPError):
            urllib.request.urlopen(base + "?token=wrong", timeout=5)
        page = urllib.request.urlopen(base + f"?token={address.token}", timeout=5).read()
        assert b"teleop.js" in page
    finally:
        server.stop()


def test_loopback_needs_no_token():
    server = PageServer(Bridge(4), port=0)
    address = server.start()
    try:
        assert address.token is None and address.url.startswith("http://127.0.0.1:")
        script = urllib.request.urlopen(address.url + "teleop.js", timeout=5).read()
        page = urllib.request.urlopen(address.url, timeout=5).read()
        assert b"WebSocket" in script
        for text in (script, page):  # nothing fetched from elsewhere
            assert b"http://" not in text and b"https://" not in text and b"//cdn" not in text
    finally:
        server.stop()


@pytest.mark.parametrize(
    "args, mentions",
    [
        (["--task", "reach-v3", "--algorithm", "{algo: td3}"], "uses no human"),
        (["--task", "reach-v3", "--human-name", "a b"], "--human-name"),
        (["--task", "reach-v3", "--name", "bad"], "-vN"),
    ],
)
def test_bad_input_exits_2(args, mentions, tmp_path):
    done = run_cli("teleop", *args, "--results", str(tmp_path))
    assert done.returncode == 2, done.stderr
    assert mentions in done.stderr + done.stdout


# --- the browser ----------------------------------------------------------------------------


def _browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1100,860"):
        options.add_argument(flag)
    return webdriver.Chrome(service=Service(DRIVER), options=options)


def _until(condition, timeout=20.0, what="the condition"):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = condition()
        if value:
            return value
        time.sleep(0.02)
    raise AssertionError(f"timed out waiting for {what}")


@needs_browser
def test_a_person_in_the_browser(tmp_path, caplog, monkeypatch):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    from benchsuite.teleop.loop import teleop

    task = TASKS.get("reach-v3")
    algorithm = validate_algorithm(
        {"algo": "hg_dagger", "hidden": [32, 32], "refit_every": 50, "updates_per_fit": 20}
    )
    person = RemotePersonConfig(name="browser-script", device="keyboard", rate_hz=RATE)
    budget = Budget(env_steps=300, eval_every=300, eval_episodes=1, horizon=60)
    bridge = Bridge(4)
    server = PageServer(bridge, port=0)
    address = server.start()
    results, datasets = tmp_path / "results", tmp_path / "datasets"
    outcome: dict = {}

    def run():
        try:
            outcome["done"] = teleop(
                task, algorithm, person, budget, 0, bridge, results, datasets, "browser-v0", []
            )
        except BaseException as error:
            outcome["error"] = error

    loop = threading.Thread(target=run, daemon=True)
    caplog.set_level(logging.WARNING, logger="benchsuite.teleop")
    driver = _browser()
    started = time.monotonic()
    try:
        loop.start()
        time.sleep(0.5)
        assert bridge.state()[1].get("env_steps", 0) == 0  # no page yet: the run waits
        driver.get(address.url)
        steps = lambda: bridge.state()[1].get("env_steps", 0)  # noqa: E731
        _until(lambda: steps() >= 20, what="the agent's first steps")
        assert driver.find_element(By.ID, "who").text == "agent in control"

        # Hold Space and D for HOLD_S seconds: the person in control, steering +x (D goes down
        # first and up last, so that every step in control has it held).
        ActionChains(driver).key_down("d").key_down(Keys.SPACE).perform()
        _until(lambda: bridge.state()[1].get("takeover"), what="the takeover")
        held_from = steps()
        time.sleep(HOLD_S / 2)
        assert driver.find_element(By.ID, "who").text == "you are in control"
        time.sleep(HOLD_S / 2)
        ActionChains(driver).key_up(Keys.SPACE).key_up("d").perform()
        _until(lambda: not bridge.state()[1].get("takeover"), what="the release")
        held_steps = steps() - held_from

        # A closed tab pauses the run, reopening the URL resumes it.
        driver.get("about:blank")
        _until(lambda: bridge.state()[1]["pages"] == 0, what="the page to go")
        time.sleep(0.3)  # a step under way (a refit) ends
        paused_at = steps()
        time.sleep(0.4)
        assert steps() == paused_at
        driver.get(address.url)
        _until(lambda: steps() > paused_at + 5, what="the run to resume")

        # The pause and resume buttons.
        driver.find_element(By.ID, "pause").click()
        _until(lambda: bridge.state()[1]["paused"], what="the pause")
        time.sleep(0.3)  # a step under way (a refit) ends
        paused_at = steps()
        time.sleep(0.3)
        assert steps() == paused_at
        assert driver.find_element(By.ID, "who").text == "paused"
        driver.find_element(By.ID, "resume").click()
        _until(lambda: steps() > paused_at + 5, what="the run to resume")

        # Malformed messages from the page are logged and counted; the run goes on.
        driver.execute_script(
            "teleop.ws.send('not json');"
            'teleop.ws.send(\'{"type": "command", "takeover": true,'
            ' "action": [NaN,0,0,0]}\');'
            "teleop.ws.send(JSON.stringify({type: 'command', takeover: 'yes', action: [0,0,0,0]}));"
            "teleop.ws.send('x'.repeat(100000));"
        )
        _until(lambda: bridge.rejected >= 4, what="the rejections")
        _until(lambda: driver.find_element(By.ID, "rejected").text not in ("0", ""), 5)
        loop.join(60)
        assert not loop.is_alive(), "the run did not end"
    finally:
        driver.quit()
        bridge.close()
        server.stop()
    browser_s = time.monotonic() - started
    assert "error" not in outcome, outcome.get("error")
    assert sum("rejected a message" in r.getMessage() for r in caplog.records) >= 4
    done = outcome["done"]

    # An ordinary run folder.
    summary = read_summary(done.run_dir)
    assert summary is not None and summary.status == "done" and summary.env_steps == 300
    assert len(read_curve(done.run_dir)["env_steps"]) == 2
    assert (done.run_dir / "model.pt").is_file()

    # The dataset holds what was pressed.
    recording = read_dataset("reach-v3/browser-v0", datasets)
    assert recording.metadata["person"]["name"] == "browser-script"
    assert recording.metadata["person"]["device"] == "keyboard"
    takeover, actions = recording["takeover"], recording["actions"]
    proposals, observations = recording["proposal"], recording["obs"]
    starts = recording["takeover_start"]
    assert 1 <= starts.sum() <= 2  # one hold (two where an episode ended within it)
    assert abs(takeover.sum() - held_steps) <= 3, (takeover.sum(), held_steps)
    assert abs(takeover.sum() - HOLD_S * RATE) <= 0.5 * HOLD_S * RATE
    np.testing.assert_array_equal(actions[takeover], np.tile(PRESSED, (takeover.sum(), 1)))
    np.testing.assert_array_equal(actions[~takeover], proposals[~takeover])
    judge_rule = RemotePerson(person, task, 0, bridge)
    agent_violation, violation = recording["agent_violation"], recording["violation"]
    for t in range(len(actions)):
        assert agent_violation[t] == judge_rule.violates(observations[t], proposals[t])
        assert violation[t] == judge_rule.violates(observations[t], actions[t])

    figures = judge(recording, task)
    assert figures["human_steps"] == takeover.sum()
    fitted = fit(recording, task)
    assert fitted.rule == "direction"
    monkeypatch.setenv("BENCHSUITE_DATASETS", str(datasets))  # a suite's recorded human reads it
    recorded = make_human({"model": "dataset", "dataset": "browser-v0"}, task, 0)
    assert recorded.dataset.human_steps == takeover.sum()
    print(f"browser part {browser_s:.1f} s; figures {json.dumps(figures)[:300]}")


def test_ctrl_c_keeps_the_finished_episodes(tmp_path, monkeypatch):
    """Interrupted at step 130 of 300 (episodes of 40 steps): the run is marked failed, the
    three finished episodes are a readable dataset, the one in flight is dropped."""
    from benchsuite.teleop import loop

    step = loop.TeleopSession.step

    def interrupted(self, action):
        if self.env_steps == 130:
            raise KeyboardInterrupt
        return step(self, action)

    monkeypatch.setattr(loop.TeleopSession, "step", interrupted)
    task = TASKS.get("reach-v3")
    bridge = Bridge(4)
    bridge.page_opened()  # a page that never steps in
    person = RemotePersonConfig(name="nobody", rate_hz=100.0)
    budget = Budget(
        env_steps=300, eval_every=300, eval_episodes=1, horizon=40, end_on_success=False
    )
    algorithm = validate_algorithm({"algo": "hg_dagger", "hidden": [16]})
    with pytest.raises(KeyboardInterrupt):
        loop.teleop(
            task, algorithm, person, budget, 0, bridge, tmp_path, tmp_path / "d", "cut-v0", []
        )
    (run_dir,) = (tmp_path / "teleop").iterdir()
    summary = read_summary(run_dir)
    assert summary is not None and summary.status == "failed" and summary.error == "interrupted"
    recording = read_dataset("reach-v3/cut-v0", tmp_path / "d")
    assert len(recording) == 120 and recording["episode_end"].sum() == 3
    assert recording.metadata["interrupted"] == "interrupted"
    assert not (tmp_path / "d" / ".staging").exists()


def test_a_snapshot_carries_the_scene_to_another_env():
    """The hand, the object and the goal of one env, set into another of the same task."""
    task = TASKS.get("pick-place-v3")
    source, target = task.make_env(1, 50), task.make_env(2, 50)
    source.reset(seed=1)
    target.reset(seed=2)
    for _ in range(5):
        source.step(source.action_space.sample())
    here, there = simulator(source), simulator(target)
    Snapshot.of(here).apply(there)
    np.testing.assert_allclose(there.tcp_center, here.tcp_center)
    np.testing.assert_allclose(there._get_pos_objects(), here._get_pos_objects())
    goal = here.model.site("goal").id
    np.testing.assert_allclose(there.model.site_pos[goal], here.model.site_pos[goal])
    source.close()
    target.close()


def test_the_camera_without_a_backend_is_bad_input_naming_the_packages(tmp_path, monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "egl")
    monkeypatch.setenv("__EGL_VENDOR_LIBRARY_FILENAMES", "/none")
    done = run_cli("teleop", "--task", "reach-v3", "--camera", "--results", str(tmp_path))
    assert done.returncode == 2, done.stderr
    assert "libosmesa6" in flat(done.stderr) and "libgl1-mesa-dri" in flat(done.stderr)
    assert "Traceback" not in done.stderr and "open http" not in done.stdout
    bad = run_cli("teleop", "--task", "reach-v3", "--camera", "--camera-size", "3x2")
    assert bad.returncode == 2 and "--camera-size" in flat(bad.stderr)


@needs_browser
@needs_rendering
def test_camera_frames_on_the_page_keep_the_step_rate(tmp_path):
    """--camera at 160x120 (320x240 for the screenshot): the page shows frames and their
    rate; the steps hold the rate."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    from benchsuite.teleop.loop import teleop

    screenshot = os.environ.get("BENCHSUITE_SCREENSHOT") == "1"
    size = (320, 240) if screenshot else (160, 120)
    task = TASKS.get("reach-v3")
    algorithm = validate_algorithm({"algo": "hg_dagger", "hidden": [16], "refit_every": 1000})
    person = RemotePersonConfig(name="camera-script", rate_hz=CAMERA_RATE)
    budget = Budget(env_steps=100, eval_every=100, eval_episodes=1, horizon=40)
    bridge = Bridge(4)
    server = PageServer(bridge, port=0)
    address = server.start()
    outcome: dict = {}

    def run():
        try:
            outcome["done"] = teleop(
                task,
                algorithm,
                person,
                budget,
                0,
                bridge,
                tmp_path,
                tmp_path / "d",
                "camera-v0",
                [],
                camera_size=size,
            )
        except BaseException as error:
            outcome["error"] = error

    loop = threading.Thread(target=run, daemon=True)
    driver = _browser()
    try:
        loop.start()
        driver.get(address.url)
        steps = lambda: bridge.state()[1].get("env_steps", 0)  # noqa: E731
        shown = "return document.getElementById('camera').naturalWidth"
        _until(lambda: driver.execute_script(shown) == size[0], what="a frame on the page")
        assert driver.find_element(By.ID, "camera").get_attribute("src").startswith("blob:")
        start, started = steps(), time.perf_counter()
        _until(lambda: steps() >= 90, what="90 steps")
        rate = (steps() - start) / (time.perf_counter() - started)
        _until(lambda: driver.find_element(By.ID, "camera_fps").text not in ("-", ""), 5)
        fps = float(driver.find_element(By.ID, "camera_fps").text)
        if screenshot:
            ActionChains(driver).key_down(Keys.SPACE).perform()
            _until(lambda: driver.find_element(By.ID, "who").text == "you are in control")
            driver.save_screenshot(str(Path(__file__).parents[1] / "docs" / "teleop.png"))
            ActionChains(driver).key_up(Keys.SPACE).perform()
        loop.join(60)
        assert not loop.is_alive(), "the run did not end"
    finally:
        driver.quit()
        bridge.close()
        server.stop()
    assert "error" not in outcome, outcome.get("error")
    done = outcome["done"]
    assert done.frames >= 1 and done.frame_s is not None
    assert rate >= 0.9 * CAMERA_RATE, rate
    print(f"steps {rate:.1f}/s at {CAMERA_RATE:g}; camera {fps} frames/s, {done.frame_s:.2f} s")
