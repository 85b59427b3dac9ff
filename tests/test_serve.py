"""``actionwords serve``: the live episode against ``act``, the HTTP API, and the page in a real headless Chromium.

The server runs in a child process on a free port, serving a ``--quick`` run
trained once for the module. The browser is Debian's ``/usr/bin/chromium``
driven by Playwright (never a downloaded browser); without it these tests are
skipped on a developer's machine and fail in CI (``CI`` set), where
``.ci/run`` installs it.
"""

from __future__ import annotations

import http.client
import json
import os
import queue
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
import urllib.parse
from pathlib import Path

import numpy as np
import pytest

from actionwords import cli, serve
from actionwords.lexicon import Scene, all_commands

CHROMIUM = os.environ.get("ACTIONWORDS_CHROMIUM", "/usr/bin/chromium")
SCENE = "red ball, green block, blue cylinder"
VERDICT = re.compile(r"^(SUCCESS|FAILED)$")


# ---------------------------------------------------------------------------- fixtures


# (the pipeline is reached through serve's own imports of it, and the command line, only)


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("serve") / "run"
    assert cli.main(["train", "--quick", "--seed", "1", "--out", str(out), "--no-progress"]) == 0
    return out


@pytest.fixture(scope="module")
def run(quick_run):
    return serve.load_run(quick_run)


@pytest.fixture(scope="module")
def retina(run):
    cache = serve.RetinaCache(run.config.vision)  # one world renders every scene, as dataset.build does
    yield cache
    cache.close()


@pytest.fixture(scope="module")
def long_jobs(run, retina) -> list[tuple[str, str, str]]:
    """Four (command, scene, seed) whose episodes last 20 steps or more with this run: time to watch them run.

    The first is "push red" in SCENE. Found by stepping ``LiveEpisode`` (no rendering), so the browser
    tests that need a running episode do not depend on how soon the quick actor happens to succeed."""
    scenes = (SCENE, "green cylinder, red ball, blue block")
    jobs = []
    for k, command in enumerate(("push red", "push ball", "touch green", "point block")):
        for seed in range(1, 200):
            episode = serve.LiveEpisode(run, retina)
            try:
                episode.start(serve.parse_command(command), Scene.parse(scenes[k % 2]), seed)
                for _ in range(20):
                    episode.step()
                    if not episode.running:
                        break
                else:
                    jobs.append((command, scenes[k % 2], str(seed)))
                    break
            finally:
                episode.close()
        else:
            pytest.fail(f"no seed gives \"{command}\" 20 steps")
    return jobs


def address(server, command: str, scene: str, seed: str, speed: int) -> str:
    """The page's address with its form filled in."""
    return server.url + "?" + urllib.parse.urlencode({"command": command, "scene": scene, "seed": seed,
                                                      "speed": speed})


class Server:
    """``actionwords serve RUN --port 0`` in a child process; ``url`` from the line it prints."""

    def __init__(self, run_dir: Path, *extra: str):
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1", MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"),
                   PYTHONUNBUFFERED="1")
        self.proc = subprocess.Popen([sys.executable, "-m", "actionwords", "serve", str(run_dir), "--port", "0",
                                      *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        lines: queue.Queue = queue.Queue()
        threading.Thread(target=lambda: [lines.put(line) for line in self.proc.stdout], daemon=True).start()
        self.stderr: list[str] = []
        threading.Thread(target=lambda: [self.stderr.append(line) for line in self.proc.stderr], daemon=True).start()
        try:
            first = lines.get(timeout=60)
        except queue.Empty:
            self.stop()
            raise AssertionError("the server printed nothing in 60 s: " + "".join(self.stderr)[-2000:])
        m = re.search(r"(http://\S+/)", first)
        assert m, f"no URL in {first!r}; stderr: {''.join(self.stderr)[-2000:]}"
        self.first_line, self.url = first, m.group(1)
        self.port = int(self.url.rstrip("/").rsplit(":", 1)[1])
        self.wait_until(lambda: self.get("/api/status")[0] == 200, 30)

    def get(self, path: str) -> tuple[int, bytes]:
        return self.raw("GET", path)

    def raw(self, method: str, path: str, body: bytes | None = None, headers: dict | None = None):
        """A request with the path sent exactly as given (no client-side normalisation)."""
        conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=60)
        try:
            conn.request(method, path, body=body, headers=headers or {})
            resp = conn.getresponse()
            return resp.status, resp.read()
        except OSError:
            return 0, b""
        finally:
            conn.close()

    def post_json(self, path: str, payload) -> tuple[int, dict]:
        data = payload if isinstance(payload, bytes) else json.dumps(payload).encode()
        status, body = self.raw("POST", path, data, {"Content-Type": "application/json"})
        return status, json.loads(body)

    def status(self) -> dict:
        return json.loads(self.get("/api/status")[1])

    @staticmethod
    def wait_until(check, timeout: float, what: str = "condition") -> None:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if check():
                return
            time.sleep(0.1)
        raise AssertionError(f"{what} not reached in {timeout} s")

    def stop(self, sig=signal.SIGINT, timeout: float = 20) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        return self.proc.returncode


@pytest.fixture(scope="module")
def server(quick_run):
    s = Server(quick_run)
    yield s
    s.stop()


@pytest.fixture(scope="module")
def browser():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        missing = "playwright (pip install -e '.[test]')"
    else:
        missing = None if shutil.which(CHROMIUM) or Path(CHROMIUM).is_file() else \
            f"{CHROMIUM} (apt-get install chromium chromium-driver)"
    if missing:
        if os.environ.get("CI"):
            pytest.fail(f"the browser tests need {missing}; .ci/run installs it")
        pytest.skip(f"the browser tests need {missing}")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True,
                              args=["--no-sandbox", "--disable-dev-shm-usage", "--disable-gpu"])
        yield b
        b.close()


def open_page(browser, server, errors: list | None = None, frames: list | None = None):
    """A new tab on the page, its first frame shown; ``errors`` collects its script errors, ``frames`` the JPEGs."""
    page = browser.new_page(viewport={"width": 1240, "height": 980})
    if errors is not None:
        page.on("pageerror", lambda e: errors.append(str(e)))
    if frames is not None:
        page.on("websocket", lambda ws: ws.on(
            "framereceived", lambda f: frames.append(f) if isinstance(f, bytes) else None))
    page.goto(server.url)
    page.wait_for_function("Number(document.getElementById('view').dataset.frames) >= 1", timeout=30000)
    return page


def text(page, selector: str) -> str:
    return page.inner_text(selector).strip()


def wait_verdict(page, pattern: str = "SUCCESS|FAILED", timeout: float = 60000) -> str:
    page.wait_for_function(f"/^({pattern})$/.test(document.getElementById('verdict').textContent.trim())",
                           timeout=timeout)
    return text(page, "#verdict")


def steps_shown(page) -> int:
    m = re.search(r"step (\d+)/", text(page, "#step"))
    return int(m.group(1)) if m else 0


# ---------------------------------------------------------------------------- in process


def test_namer_stream_equals_the_namer_on_the_whole_episode(run):
    namer = run.model.namer
    rng = np.random.default_rng(0)
    inputs = rng.normal(size=(25, namer.n_inputs))
    stream = serve.NamerStream(namer)
    stepped = np.array([stream.push(u) for u in inputs])
    np.testing.assert_allclose(stepped, namer.outputs(inputs), rtol=0, atol=1e-10)


@pytest.mark.parametrize("command, scene, seed", [("push red", SCENE, 3), ("touch ball", None, 5)])
def test_live_episode_left_alone_is_act(run, retina, command, scene, seed):
    episode = serve.LiveEpisode(run, retina)
    try:
        episode.start(serve.parse_command(command), serve.parse_scene(scene), seed)
        while episode.running:
            step = episode.step()
        live, reason = episode.result(), episode.reason()
    finally:
        episode.close()
    expected = serve.act(run, command, scene=scene, seed=seed)
    for key in ("commands", "protocol", "reason", "switch_at"):  # act's account of a whole sequence
        expected.pop(key, None)
    trace, expected_trace = live.pop("trace"), expected.pop("trace")
    assert live == expected
    assert [(s["verb"], s["object"]) for s in trace] == [(s["verb"], s["object"]) for s in expected_trace]
    assert [s["stage"] for s in trace] == [s["stage"] for s in expected_trace]  # staged goals, the default
    assert step["stage"] == trace[-1]["stage"]
    np.testing.assert_allclose([s["verb_value"] for s in trace], [s["verb_value"] for s in expected_trace], atol=1e-9)
    assert step["done"] and step["success"] == expected["success"]
    if command.startswith("push"):
        assert f"moved {100 * expected['target_displacement']:.1f} of 5.0 cm" in reason or step["success"]


def test_a_changed_command_keeps_the_arm_and_gets_its_own_steps(run, retina):
    episode = serve.LiveEpisode(run, retina)
    try:
        episode.start(serve.parse_command("point green"), serve.parse_scene(SCENE), 0)
        for _ in range(5):
            episode.step()
        arm = episode.env.world.arm_angles().copy()
        begun = episode.give(serve.parse_command("push blue"))
        assert begun["target_slot"] == "right" and begun["stream_step"] == 5
        np.testing.assert_array_equal(episode.env.world.arm_angles(), arm)  # not reset
        assert episode.obs[5:8].tolist() == [0, 0, 1]  # the actor is told the new action
        n = 0
        while episode.running:
            episode.step()
            n += 1
        assert n == episode.result()["steps"] <= run.config.env.episode_steps
        assert episode.stream_steps == 5 + n
    finally:
        episode.close()


def test_default_host_is_loopback():
    args = cli.build_parser().parse_args(["serve", "somewhere"])
    assert (args.host, args.port) == ("127.0.0.1", 8000)


def test_a_bad_run_folder_is_a_one_line_error(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "actionwords", "serve", str(tmp_path / "nope")], capture_output=True,
                          text=True, timeout=120, env=dict(os.environ, OPENBLAS_NUM_THREADS="1"))
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.startswith("actionwords: error: run folder ") and proc.stderr.count("\n") == 1


@pytest.mark.parametrize("argv, words", [
    (["{empty}"], "is not a finished run folder"),
    (["{run}", "--port", "70000"], "--port 70000 must be in 0..65535"),
    (["{run}", "--port", "x"], "invalid int value"),
    (["{run}", "--host", "no.such.host.invalid"], "--host 'no.such.host.invalid'"),
])
def test_bad_arguments_are_one_line_errors(tmp_path, quick_run, capsys, argv, words):
    argv = [a.format(empty=tmp_path, run=quick_run) for a in argv]
    assert cli.main(["serve", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("actionwords: error: ") and err.count("\n") == 1 and words in err, err


# ---------------------------------------------------------------------------- the server over HTTP


def test_listens_on_loopback_only_by_default(server):
    assert server.url.startswith("http://127.0.0.1:")
    with open("/proc/net/tcp") as fh:  # local address of the listening socket (state 0A): 127.0.0.1 only
        rows = [line.split() for line in fh.readlines()[1:]]
    mine = [r for r in rows if r[3] == "0A" and int(r[1].split(":")[1], 16) == server.port]
    assert mine and all(r[1].split(":")[0] == "0100007F" for r in mine)
    with open("/proc/net/tcp6") as fh:
        assert not any(line.split()[3] == "0A" and int(line.split()[1].split(":")[1], 16) == server.port
                       for line in fh.readlines()[1:])


def test_api_act_answers_as_act_json(server, run):
    status, body = server.post_json("/api/act", {"command": "push red", "scene": SCENE, "seed": 3})
    assert status == 200, body
    assert body == serve.jsonable(serve.act(run, "push red", scene=SCENE, seed=3))


@pytest.mark.parametrize("payload, words", [
    ({"command": "jump red"}, "unknown action word 'jump'"),
    ({"command": "push purple"}, "unknown object word 'purple'"),
    ({"command": "push"}, "must be two words"),
    ({"command": 7}, "must be text"),
    ({}, "must be text"),
    ({"command": "push red", "scene": "red ball, red block, blue cylinder"}, "appears twice"),
    ({"command": "push red", "scene": "a table"}, "must name 3 objects"),
    ({"command": "push red", "seed": -1}, "seed -1"),
    ({"command": "push red", "seed": 2**32}, "seed"),
    ({"command": "push red", "seed": "3"}, "seed"),
    ({"command": "push red", "seed": 1.5}, "seed"),
    ({"command": "push red", "seed": True}, "seed"),
    ({"command": "push red", "video": "x.mp4"}, "unknown key(s) video"),
    ([1, 2], "JSON object"),
    (b"{not json", "not JSON"),
])
def test_api_act_bad_input_is_400_with_one_line(server, payload, words):
    status, body = server.post_json("/api/act", payload)
    assert status == 400
    assert set(body) == {"error"} and "\n" not in body["error"] and words in body["error"]


def test_server_keeps_serving_after_bad_requests(server):
    assert server.raw("POST", "/api/act", b'{"command": "push red"}', {"Content-Type": "text/plain"})[0] == 415
    assert server.post_json("/api/act", {"command": "nonsense"})[0] == 400
    status, body = server.post_json("/api/act", {"command": "touch ball", "seed": 4})
    assert status == 200 and body["command"] == "touch ball" and body["seed"] == 4
    assert Scene.parse(body["scene"]) == serve.scene_for(4)


@pytest.mark.parametrize("path", [
    "/static/../serve.py", "/static/..%2fserve.py", "/static/%2e%2e%2fserve.py", "/static/%2E%2E/serve.py",
    "/static/..%2F..%2Fpyproject.toml", "/static//etc/passwd", "/static/%2fetc%2fpasswd", "/static/..",
    "/../../../../etc/passwd", "/static/....//serve.py", "/static/app.js%00.py", "/static/__init__.py",
    "/static/.%2e/lexicon.py",
])
def test_static_files_only_from_the_page_folder(server, path):
    status, body = server.get(path)
    assert status == 404
    assert b"import" not in body and b"root:" not in body


def test_another_sites_page_cannot_open_a_tab(server):
    handshake = {"Connection": "Upgrade", "Upgrade": "websocket", "Sec-WebSocket-Version": "13",
                 "Sec-WebSocket-Key": "dGhlIHNhbXBsZSBub25jZQ=="}
    assert server.raw("GET", "/ws", headers={**handshake, "Origin": "http://evil.example"})[0] == 403
    conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=30)
    try:  # the page's own origin is let in (101, then the connection is the WebSocket's)
        conn.request("GET", "/ws", headers={**handshake, "Origin": f"http://127.0.0.1:{server.port}"})
        assert conn.getresponse().status == 101
    finally:
        conn.close()


def test_page_files_are_served(server):
    for path, what in (("/", b"<!doctype html>"), ("/static/app.js", b"WebSocket"), ("/static/style.css", b"#view")):
        status, body = server.get(path)
        assert status == 200 and what in body


def test_info_lists_only_valid_commands(server):
    info = json.loads(server.get("/api/info")[1])
    assert info["commands"] == [str(c) for c in all_commands()]
    assert len(info["scenes"]) == 36


# ---------------------------------------------------------------------------- the page in Chromium


def test_page_runs_changes_and_chains_commands(browser, server, long_jobs):
    seed = long_jobs[0][2]
    errors: list[str] = []
    frames: list[bytes] = []
    page = open_page(browser, server, errors, frames)
    try:
        page.select_option("#speed", "25")
        page.select_option("#scene", SCENE)
        page.fill("#seed", seed)
        # the command box suggests valid commands only, and refuses others
        page.click("#command")
        page.keyboard.type("pu")
        suggested = page.locator("#suggest li").all_inner_texts()
        assert suggested and set(suggested) <= {str(c) for c in all_commands()}
        assert all(s.startswith("push ") for s in suggested) and len(suggested) == 6
        page.fill("#command", "push purple")
        assert page.is_disabled("#go")
        page.fill("#command", "")
        page.keyboard.type("push red")
        assert page.is_enabled("#go")

        page.click("#go")
        page.wait_for_function("/step ([3-9]|[1-9][0-9])\\//.test(document.getElementById('step').textContent)",
                               timeout=30000)
        early = page.locator("#view").screenshot()
        sentence = text(page, "#sentence").split()
        assert len(sentence) == 2 and sentence[0] in ("point", "touch", "push")
        assert page.locator("#slots .slot.attended").count() == 1
        assert re.match(r"stage (rise|over|behind|low|goal) · hand to goal ", text(page, "#measures"))
        assert "the localizer says" in text(page, "#attended")

        # change the command mid-way: the first ends REPLACED, the second runs from where the arm is
        page.fill("#command", "point blue")
        page.click("#change")
        page.wait_for_function("document.querySelectorAll('#log li').length >= 2", timeout=30000)
        first = page.locator("#log li").nth(0).inner_text()
        assert "push red" in first and "REPLACED" in first
        # chain a third while the second runs: queued, then carried out without a reset
        page.fill("#command", "touch ball")
        page.click("#chain")
        page.wait_for_function("/touch ball/.test(document.getElementById('chainlist').textContent)"
                               " || document.querySelectorAll('#log li').length >= 3", timeout=30000)
        page.select_option("#speed", "0")  # the rest as fast as it goes
        page.wait_for_function("document.querySelectorAll('#log li').length >= 3", timeout=90000)
        second = page.locator("#log li").nth(1).inner_text()
        assert "point blue" in second and re.search(r"(SUCCESS|FAILED) ", second), second
        verdict = wait_verdict(page)
        assert VERDICT.match(verdict)
        reason = text(page, "#reason")
        assert re.search(r"(hand|target|arm|the \w+ \w+) .*\((in|after) \d+ steps\)$", reason), reason
        result = json.loads(page.locator("#result").text_content())
        assert result["command"] == "touch ball" and result["scene"] == SCENE and result["seed"] == int(seed)
        late = page.locator("#view").screenshot()
        assert late != early  # the view changed
        jpegs = [f for f in frames if f[:2] == b"\xff\xd8"]
        assert len(jpegs) >= 5 and len(set(jpegs)) >= 5  # frames streamed, and they differ
        assert len(page.locator("#log li").all()) == 3
        assert not errors, errors
    finally:
        page.close()


def test_four_tabs_each_get_their_own_episode(browser, server, long_jobs):
    jobs = long_jobs
    context = browser.new_context(viewport={"width": 1240, "height": 980})
    try:
        pages = []
        for command, scene, seed in jobs:  # the address fills the form
            page = context.new_page()
            page.goto(address(server, command, scene, seed, 2))
            pages.append(page)
        for page in pages:
            page.wait_for_function("Number(document.getElementById('view').dataset.frames) >= 1", timeout=30000)
        server.wait_until(lambda: server.status()["connections"] >= 4, 10, "four connections")
        for page in pages:
            page.click("#go")
        server.wait_until(lambda: server.status()["running"] == 4, 20, "four episodes at once")
        for page, (command, scene, seed) in zip(pages, jobs):  # each tab shows its own episode, moving
            page.wait_for_function("/step [1-9]/.test(document.getElementById('step').textContent)", timeout=30000)
            assert text(page, "#log li b") == command
            assert [o.strip() for o in page.locator("#slots .obj").all_inner_texts()] == \
                [o.strip() for o in scene.split(",")]
            assert f"--seed {seed}" in text(page, "#reproduce")
        assert server.status()["running"] == 4
    finally:
        context.close()
    server.wait_until(lambda: server.status()["connections"] == 0, 20, "all tabs gone")


def test_a_closed_tab_stops_its_episode(browser, server, long_jobs):
    page = browser.new_page()
    page.goto(address(server, *long_jobs[1], 2))
    page.wait_for_function("Number(document.getElementById('view').dataset.frames) >= 1", timeout=30000)
    page.click("#go")
    server.wait_until(lambda: server.status()["running"] == 1, 20, "the episode running")
    page.close()
    server.wait_until(lambda: (lambda s: s["connections"] == 0 and s["running"] == 0)(server.status()), 20,
                      "the episode stopped")


def test_stop_button_stops(browser, server, long_jobs):
    page = browser.new_page()
    try:
        page.goto(address(server, *long_jobs[2], 5))
        page.wait_for_function("Number(document.getElementById('view').dataset.frames) >= 1", timeout=30000)
        page.click("#go")
        page.wait_for_function("/step [1-9]/.test(document.getElementById('step').textContent)", timeout=30000)
        page.click("#stop")
        assert wait_verdict(page, "STOPPED") == "STOPPED"
        assert "after" in text(page, "#reason")
        server.wait_until(lambda: server.status()["running"] == 0, 10, "stopped")
    finally:
        page.close()


def test_tabs_that_leave_at_once_leave_no_trace(browser, server):
    """Tabs closed while the server sets them up, or mid-step, end quietly; the server's stderr stays clean."""
    for wait in (0, 0.5):
        page = browser.new_page()
        page.goto(server.url + "?command=push+red&speed=0")
        time.sleep(wait)
        if wait:
            page.click("#go")
        page.close()
    server.wait_until(lambda: server.status()["connections"] == 0, 20, "all tabs gone")
    assert server.status()["running"] == 0
    assert server.get("/api/status")[0] == 200
    log = "".join(server.stderr)
    assert "Traceback" not in log and "failed" not in log, log


def test_ctrl_c_stops_cleanly_with_a_tab_open(browser, server, long_jobs):
    """Last: stops the module's server."""
    page = browser.new_page()
    try:
        page.goto(address(server, *long_jobs[3], 5))
        page.wait_for_function("Number(document.getElementById('view').dataset.frames) >= 1", timeout=30000)
        page.click("#go")
        server.wait_until(lambda: server.status()["running"] == 1, 20, "the episode running")
        started = time.monotonic()
        code = server.stop(signal.SIGINT)
        assert code in (0, 130), "".join(server.stderr)
        assert time.monotonic() - started < 10
        time.sleep(0.2)
        assert "Traceback" not in "".join(server.stderr), "".join(server.stderr)
    finally:
        page.close()
