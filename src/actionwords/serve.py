"""``actionwords serve RUN``: command the trained robot from a web page.

A local web server (Starlette on uvicorn) with one page (``web/``) and two
ways in:

- ``/ws``, a WebSocket per browser tab.  Each tab has its own episode: its own
  ``ICubTableEnv``, stepped by the run's actor in a thread of its own, its
  own namer state and its own offscreen renderer.  Per step the server sends
  one JSON message (the namer's 9 outputs and words, the distances) and, at
  most ``MAX_FPS`` times a second, a JPEG of the scene.  The tab sends
  ``go`` (new scene and posture, then a command), ``change`` (a new command
  now, the arm where it is), ``chain`` (a command to carry out after the
  current one, the arm where it is), ``stop``, ``preview`` and ``settings``.
  A closed tab ends its episode.
- ``POST /api/act`` with ``{"command": ..., "scene": ..., "seed": ...}``:
  the same JSON as ``actionwords act RUN COMMAND --json``; bad input gets
  HTTP 400 ``{"error": "<one line>"}``.

The episode itself, and how it matches ``act``, is ``live.LiveEpisode``.
"""

from __future__ import annotations

# The pipeline, read in this one place.
from actionwords.experiment.act import act
from actionwords.experiment.runs import Run, load_run
from actionwords.jsonio import jsonable

import asyncio
import concurrent.futures
import json
import os
import secrets
import socket
import sys
import time
from pathlib import Path

from actionwords.checks import is_int, one_line
from actionwords.lexicon import Command
from actionwords.live import (  # noqa: F401  (the live episode, used here and by the tests as serve.*)
    SEED_LIMIT, FrameRenderer, LiveEpisode, NamerStream, RetinaCache, check_seed, judge, parse_command,
    parse_scene, scene_for,
)

#: the page's files: only these names, read from this folder, are ever served
WEB_DIR = Path(__file__).with_name("web")
#: frames per second at most per tab (rendering is the expensive part; the physics is not held back by it)
MAX_FPS = 12.0
#: the views the page offers (cameras of assets/scene.xml)
CAMERAS = ("overview", "side", "top", "eye")
#: steps per second the page offers; 0: as fast as the machine goes
SPEEDS = (2, 5, 10, 25, 0)
DEFAULT_SPEED = 10
#: ``act`` requests run at the same time at most (each renders a scene and runs an episode)
MAX_ACT_REQUESTS = 2
#: tabs connected at the same time at most (each has an env, a GL context and a thread)
MAX_TABS = 16
#: messages from one tab waiting to be applied, at most
MAX_PENDING = 64


# ---------------------------------------------------------------------------
# The web application
# ---------------------------------------------------------------------------


def _require_web() -> None:
    missing = []
    for module in ("starlette", "uvicorn"):
        try:
            __import__(module)
        except ImportError:
            missing.append(module)
    if missing:
        raise ValueError(f"'actionwords serve' needs {' and '.join(missing)}: "
                         "pip install -e '.[serve]' (or pip install starlette uvicorn websockets)")


class ServerState:
    """What the tabs share: the run, the retina images, and counters for /api/status."""

    def __init__(self, run: Run):
        self.run = run
        self.retina = RetinaCache(run.config.vision, run.model.vocab.layout)
        self.connections = 0
        self.running = 0
        self.episodes = 0
        self.act_slots = asyncio.Semaphore(MAX_ACT_REQUESTS)

    def info(self) -> dict:
        cfg, vocab = self.run.config, self.run.model.vocab
        return {
            "run": self.run.path.name,
            "seed": cfg.seed,
            "verbs": list(vocab.actions),
            "object_words": list(vocab.object_words),
            "commands": [str(c) for c in vocab.commands()],
            "scenes": [str(s) for s in cfg.scenes()],
            "units": list(vocab.sentence_units),
            "slots": list(vocab.slots),
            "cameras": list(CAMERAS),
            "speeds": list(SPEEDS),
            "default_speed": DEFAULT_SPEED,
            "episode_steps": cfg.env.episode_steps,
            "target_source": cfg.experiment.target_source,
            "namer_activation": cfg.namer.activation,
        }


class TabSession:
    """One WebSocket: its episode, the commands waiting for it, and the loop that steps it."""

    def __init__(self, state: ServerState, websocket):
        self.state, self.ws = state, websocket
        self.pool = concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="actionwords-tab")
        self.episode: LiveEpisode | None = None
        self.pending: list[dict] = []  # messages for the stepping loop, in order
        self.chain: list[Command] = []  # commands to carry out after the current one
        self.wake = asyncio.Event()
        self.speed = DEFAULT_SPEED
        self.camera = CAMERAS[0]
        self.running = False
        self.closed = False
        self._next_frame = 0.0

    async def call(self, fn, *args):
        """``fn(*args)`` in this tab's own thread (the env and its GL context live there)."""
        return await asyncio.get_running_loop().run_in_executor(self.pool, fn, *args)

    async def send(self, message: dict) -> None:
        await self.ws.send_text(json.dumps(jsonable(message), allow_nan=False))

    async def send_frame(self) -> None:
        """A JPEG of the scene now; the next one not before 1 / MAX_FPS, nor before as long as this one took
        (so that rendering, on a slow machine, takes at most half the time and the steps go on)."""
        started = time.monotonic()
        jpeg = await self.call(self.episode.frame, self.camera)
        await self.ws.send_bytes(jpeg)
        took = time.monotonic() - started
        self._next_frame = started + max(1.0 / MAX_FPS, 2.0 * took)

    def _set_running(self, value: bool) -> None:
        if value != self.running:
            self.state.running += 1 if value else -1
            self.running = value

    # -- the socket --------------------------------------------------------
    async def run(self) -> None:
        self.state.connections += 1
        runner = None
        try:
            await self.ws.accept()
            self.episode = await self.call(LiveEpisode, self.state.run, self.state.retina)
            await self.send({"type": "hello", "info": self.state.info()})
            runner = asyncio.create_task(self.step_loop())
            await self.receive_loop()
        except Exception as exc:  # the tab went away early (a send to a closed socket), or worse: one line
            if not _gone(exc):
                print(f"actionwords serve: a tab failed: {one_line(exc, with_type=True)}", file=sys.stderr, flush=True)
        finally:
            self.closed = True
            if runner is not None:
                runner.cancel()
                try:
                    await runner
                except BaseException:  # cancelled, or the socket went away mid-send
                    pass
            self._set_running(False)
            self.state.connections -= 1
            if self.episode is not None:
                self.pool.submit(self.episode.close)
            self.pool.shutdown(wait=False)

    async def receive_loop(self) -> None:
        while True:
            message = await self.ws.receive()
            if message["type"] == "websocket.disconnect":
                return
            text = message.get("text")
            try:
                if text is None:
                    raise ValueError("messages must be JSON text")
                msg = json.loads(text)
                if not isinstance(msg, dict) or not isinstance(msg.get("type"), str):
                    raise ValueError('a message is a JSON object with a "type"')
                self.accept(msg)
            except (ValueError, json.JSONDecodeError) as exc:
                await self.send({"type": "error", "error": one_line(exc)})
                continue
            self.wake.set()

    def accept(self, msg: dict) -> None:
        """Check a message from the page and queue it for the stepping loop (``ValueError`` if bad)."""
        kind = msg["type"]
        if kind in ("go", "change", "chain"):
            msg["command"] = parse_command(msg.get("command"), self.state.run.model.vocab)
        if kind in ("go", "change", "chain", "preview"):
            msg["scene"] = parse_scene(msg.get("scene"), self.state.run.model.vocab)
            seed = msg.get("seed")
            if isinstance(seed, str):  # the page's text box: empty for a new seed each time
                text = seed.strip()
                try:
                    seed = int(text) if text else None
                except ValueError:
                    raise ValueError(f"seed {seed!r} must be an integer in [0, 2**32)") from None
            msg["seed"] = secrets.randbelow(SEED_LIMIT) if seed is None else check_seed(seed)
        if len(self.pending) >= MAX_PENDING:
            raise ValueError(f"more than {MAX_PENDING} messages are waiting; slow down")
        if kind == "settings":
            if "speed" in msg and msg["speed"] not in SPEEDS:
                raise ValueError(f"speed {msg['speed']!r} must be one of {', '.join(map(str, SPEEDS))}")
            if "camera" in msg and msg["camera"] not in CAMERAS:
                raise ValueError(f"camera {msg['camera']!r} must be one of {', '.join(CAMERAS)}")
        elif kind not in ("go", "change", "chain", "stop", "preview"):
            raise ValueError(f"unknown message type {kind!r}")
        self.pending.append(msg)

    # -- the stepping loop -------------------------------------------------
    async def step_loop(self) -> None:
        while not self.closed:
            try:
                await self.step_once()
            except asyncio.CancelledError:
                raise
            except Exception as exc:  # a broken socket ends the tab; anything else is reported to it
                if self.closed or _gone(exc):
                    return
                print(f"actionwords serve: {one_line(exc, with_type=True)}", file=sys.stderr, flush=True)
                self._set_running(False)
                self.episode.halt()
                try:
                    await self.send({"type": "error", "error": one_line(exc, with_type=True)})
                except Exception:
                    return

    async def step_once(self) -> None:
        """Apply the next message, or wait for one, or run one step of the running command."""
        if self.pending:
            try:
                await self.apply(self.pending.pop(0))
            except ValueError as exc:
                await self.send({"type": "error", "error": one_line(exc)})
            return
        if not self.running:
            self.wake.clear()
            await self.wake.wait()
            return
        started = time.monotonic()
        step = await self.call(self.episode.step)
        await self.send({"type": "step", **step})
        if step["done"] or time.monotonic() >= self._next_frame:
            await self.send_frame()
        if step["done"]:
            await self.finish("SUCCESS" if step["success"] else "FAILED")
            await self.next_in_chain()
        if self.speed:
            delay = 1.0 / self.speed - (time.monotonic() - started)
            if delay > 0 and not self.pending:
                self.wake.clear()
                try:
                    await asyncio.wait_for(self.wake.wait(), delay)
                except asyncio.TimeoutError:
                    pass

    async def apply(self, msg: dict) -> None:
        kind, ep = msg["type"], self.episode
        if kind == "settings":
            self.speed = msg.get("speed", self.speed)
            self.camera = msg.get("camera", self.camera)
            if ep.scene is not None and not self.running:
                await self.send_frame()
            return
        if kind == "stop":
            self.chain.clear()
            await self.send_chain()
            if self.running:
                await self.call(ep.halt)
                await self.finish("STOPPED")
            return
        if kind == "preview":
            if self.running:
                await self.call(ep.halt)
                await self.finish("STOPPED")
            self.chain.clear()
            await self.send({"type": "episode", "preview": True, **await self.call(ep.preview, msg["scene"], msg["seed"])})
            await self.send_chain()
            await self.send_frame()
            return
        if kind == "go":
            if self.running:
                await self.call(ep.halt)
                self._set_running(False)
            self.chain.clear()
            begun = await self.call(ep.start, msg["command"], msg["scene"], msg["seed"])
            self.state.episodes += 1
            await self.send({"type": "episode", "preview": False, **ep.describe()})
            await self.send_chain()
            await self.begin(begun, "go")
            await self.send_frame()
            return
        if ep.scene is None:  # change or chain before anything: a new episode
            await self.apply({**msg, "type": "go"})
            return
        if kind == "change":
            if self.running:
                await self.call(ep.halt)
                await self.finish("REPLACED", f"replaced by \"{msg['command']}\" after {len(ep.trace)} steps")
            await self.begin(await self.call(ep.give, msg["command"]), "change")
            return
        # chain
        self.chain.append(msg["command"])
        await self.send_chain()
        if not self.running:
            await self.next_in_chain()

    async def begin(self, begun: dict, how: str) -> None:
        self._set_running(True)
        await self.send({"type": "command", "how": how, **begun})

    async def next_in_chain(self) -> None:
        if self.chain and not self.closed:
            command = self.chain.pop(0)
            await self.send_chain()
            await self.begin(await self.call(self.episode.give, command), "chain")

    async def send_chain(self) -> None:
        await self.send({"type": "chain", "chain": [str(c) for c in self.chain]})

    async def finish(self, verdict: str, reason: str | None = None) -> None:
        """Report the end of the current command: SUCCESS, FAILED, STOPPED or REPLACED, and why."""
        self._set_running(False)
        result = await self.call(self.episode.result)
        if reason is None:
            reason = await self.call(self.episode.reason)
            reason += f" ({'in' if verdict == 'SUCCESS' else 'after'} {result['steps']} steps)"
        await self.send({"type": "end", "verdict": verdict, "success": result["success"], "reason": reason,
                         "result": result})


def _gone(exc: BaseException) -> bool:
    """Whether ``exc`` says the client has gone (Starlette's, uvicorn's and websockets' ways of saying it)."""
    names = {"WebSocketDisconnect", "ClientDisconnected", "ConnectionClosed", "ConnectionClosedOK",
             "ConnectionClosedError", "BrokenPipeError", "ConnectionResetError"}
    if type(exc).__name__ in names:
        return True
    return isinstance(exc, RuntimeError) and ("close message" in str(exc) or "not connected" in str(exc).lower())


def _read_page_file(name: str) -> tuple[bytes, str] | None:
    """One of the page's own files (a plain file directly in ``WEB_DIR``), or None."""
    types = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8",
             ".css": "text/css; charset=utf-8", ".svg": "image/svg+xml", ".png": "image/png"}
    allowed = {p.name: p for p in WEB_DIR.iterdir() if p.is_file() and not p.is_symlink()
               and p.suffix in types}
    path = allowed.get(name)
    if path is None:
        return None
    return path.read_bytes(), types[path.suffix]


def create_app(run: Run):
    """The Starlette application serving ``run``."""
    _require_web()
    from starlette.applications import Starlette
    from starlette.concurrency import run_in_threadpool
    from starlette.responses import JSONResponse, Response
    from starlette.routing import Route, WebSocketRoute

    state = ServerState(run)

    def page_file(name: str) -> Response:
        found = _read_page_file(name)
        if found is None:
            return JSONResponse({"error": "not found"}, status_code=404)
        body, media = found
        return Response(body, media_type=media, headers={"Cache-Control": "no-cache"})

    async def index(request):
        return page_file("index.html")

    async def static(request):
        return page_file(request.path_params["name"])

    async def info(request):
        return JSONResponse(state.info())

    async def status(request):
        return JSONResponse({"connections": state.connections, "running": state.running,
                             "episodes": state.episodes})

    def bad(text: str, code: int = 400) -> JSONResponse:
        return JSONResponse({"error": " ".join(str(text).split())}, status_code=code)

    async def api_act(request):
        if request.headers.get("content-type", "").split(";")[0].strip().lower() != "application/json":
            return bad("send the request as application/json", 415)
        try:
            body = json.loads(await request.body())
        except (json.JSONDecodeError, UnicodeDecodeError):
            return bad('the body is not JSON; send {"command": "push red", "scene": "...", "seed": 0}')
        if not isinstance(body, dict):
            return bad('the body must be a JSON object like {"command": "push red"}')
        unknown = sorted(set(body) - {"command", "scene", "seed"})
        if unknown:
            return bad(f"unknown key(s) {', '.join(unknown)}; known: command, scene, seed")
        try:
            command = str(parse_command(body.get("command"), state.run.model.vocab))
            scene = parse_scene(body.get("scene"), state.run.model.vocab)
            seed = None if body.get("seed") is None else check_seed(body["seed"])
        except ValueError as exc:
            return bad(one_line(exc))
        async with state.act_slots:
            try:
                result = await run_in_threadpool(act, run, command, None if scene is None else str(scene), seed)
            except ValueError as exc:
                return bad(one_line(exc))
            except Exception as exc:  # the server keeps serving; the client learns what went wrong
                print(f"actionwords serve: /api/act failed: {one_line(exc, with_type=True)}", file=sys.stderr)
                return bad(f"internal error: {one_line(exc, with_type=True)}", 500)
        return JSONResponse(result)

    async def tab(websocket):
        origin = websocket.headers.get("origin")
        host = websocket.headers.get("host")
        if origin is not None and host is not None and origin.split("://", 1)[-1] != host:
            await websocket.close(code=1008)  # another site's page may not drive this robot
            return
        if state.connections >= MAX_TABS:
            await websocket.close(code=1013, reason=f"{MAX_TABS} tabs are open already")
            return
        await TabSession(state, websocket).run()

    app = Starlette(routes=[
        Route("/", index),
        Route("/static/{name}", static),
        Route("/api/info", info),
        Route("/api/status", status),
        Route("/api/act", api_act, methods=["POST"]),
        WebSocketRoute("/ws", tab),
    ])
    app.state.tabs = state
    return app


# ---------------------------------------------------------------------------
# The command
# ---------------------------------------------------------------------------


def listen(host: str, port: int) -> socket.socket:
    """A bound socket on (host, port); port 0 takes a free one. ``ValueError`` (one line) if it cannot."""
    if not is_int(port) or not 0 <= port <= 65535:
        raise ValueError(f"--port {port!r} must be in 0..65535")
    try:
        family, kind, proto, _, address = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0]
    except socket.gaierror as exc:
        raise ValueError(f"--host {host!r}: {exc.strerror}") from None
    sock = socket.socket(family, kind, proto)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(address)
    except OSError as exc:
        sock.close()
        raise ValueError(f"cannot listen on {host}:{port}: {exc.strerror or exc}") from None
    return sock


def url_of(sock: socket.socket) -> str:
    host, port = sock.getsockname()[:2]
    if ":" in host:
        host = f"[{host}]"
    return f"http://{host}:{port}/"


def serve(run_dir: str | os.PathLike, host: str = "127.0.0.1", port: int = 8000) -> int:
    """Serve the page for the run in ``run_dir`` until Ctrl-C."""
    _require_web()
    import uvicorn

    if not is_int(port) or not 0 <= port <= 65535:
        raise ValueError(f"--port {port!r} must be in 0..65535")
    run = load_run(run_dir)
    app = create_app(run)
    sock = listen(host, port)
    sock.listen(128)  # connections wait in the backlog from now on, until the server takes them
    print(f"actionwords serve: {run.path} at {url_of(sock)}  (Ctrl-C stops)", flush=True)
    config = uvicorn.Config(app, log_level="warning", lifespan="off", ws="websockets-sansio",
                            timeout_graceful_shutdown=3, access_log=False)
    uvicorn.Server(config).run(sockets=[sock])
    return 0
