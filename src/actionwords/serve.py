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

An episode starts as ``act`` starts one (the same scene for a seed, the same
posture, the localizer's answer from the scene's eye image at rest), so a
``go`` with a scene and a seed, left alone, ends with the same result as
``act`` with that scene and seed.  Every command, the first one, a changed
one or a chained one, gets up to ``env.episode_steps`` steps from the moment
it is given, and ends at the first step at which it succeeds
(``env.terminate_on_success``).  The namer hears one stream: its reservoir
is not reset when the command changes, only when ``go`` resets the arm.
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
from typing import Any

import numpy as np

from actionwords import dataset
from actionwords.checks import is_int, one_line
from actionwords.lexicon import (
    ACTIONS,
    N_ACTIONS,
    N_SLOTS,
    OBJECT_WORDS,
    SENTENCE_UNITS,
    SLOTS,
    Command,
    Scene,
    all_commands,
    all_scenes,
    one_hot,
)
from actionwords.seeding import component_rng, component_seed
from actionwords.vision import retina_image
from actionwords.world.env import ICubTableEnv

#: the page's files: only these names, read from this folder, are ever served
WEB_DIR = Path(__file__).with_name("web")
#: the size of the streamed view
FRAME_WIDTH, FRAME_HEIGHT = 480, 360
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
SEED_LIMIT = 2**32


# ---------------------------------------------------------------------------
# One browser tab's robot
# ---------------------------------------------------------------------------


def scene_for(seed: int) -> Scene:
    """The scene ``act`` draws for ``seed`` when it is given none."""
    scenes = all_scenes()
    return scenes[int(component_rng(seed, "act.scene").integers(len(scenes)))]


def check_seed(seed: Any) -> int:
    if not is_int(seed) or not 0 <= int(seed) < SEED_LIMIT:
        raise ValueError(f"seed {seed!r} must be an integer in [0, 2**32)")
    return int(seed)


def parse_scene(text: Any) -> Scene | None:
    """A scene's text, or None / "" / "random" for the one the seed draws."""
    if text is None or (isinstance(text, str) and text.strip().lower() in ("", "random")):
        return None
    if not isinstance(text, str):
        raise ValueError(f"scene {text!r} must be text like 'red ball, green block, blue cylinder' or 'random'")
    return Scene.parse(text)


def parse_command(text: Any) -> Command:
    if not isinstance(text, str):
        raise ValueError(f"command {text!r} must be text like 'push red'")
    return Command.parse(text)


class RetinaCache:
    """The localizer's IMAGE of each scene (the eye camera's retina image, arm at rest), rendered once.

    As ``dataset.build`` renders them, by one world and one camera, which live in a thread of their own.
    """

    def __init__(self, vision):
        self.vision = vision
        self._images: dict[Scene, np.ndarray] = {}
        self._pool = concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="actionwords-retina")
        self._world = self._camera = None

    def __call__(self, scene: Scene) -> np.ndarray:
        image = self._images.get(scene)
        return image if image is not None else self._pool.submit(self._render, scene).result()

    def _render(self, scene: Scene) -> np.ndarray:
        if scene not in self._images:
            if self._world is None:
                from actionwords.world.camera import Camera
                from actionwords.world.physics import TableWorld

                self._world = TableWorld()
                self._camera = Camera(self._world.model)
            rgb = dataset.render_scene(self._world, self._camera, scene)
            self._images[scene] = retina_image(rgb, self.vision)
        return self._images[scene]

    def close(self) -> None:
        if self._camera is not None:
            self._pool.submit(self._camera.close).result()
            self._camera = None
        self._pool.shutdown(wait=True)


class NamerStream:
    """The namer stepped one input at a time: ``ActionNamer.outputs`` of the inputs so far, last row."""

    def __init__(self, namer):
        if namer.Wout is None:
            raise ValueError("the run's namer has no readout")
        self.namer = namer
        self.x = np.zeros(namer.config.units)
        self._f = np.tanh if namer.config.activation == "tanh" else None

    def push(self, u: np.ndarray) -> np.ndarray:
        """x(t) = (1 - lr) x(t-1) + lr f(W x(t-1) + Win u(t) + b); returns y(t) (9 values)."""
        nm, lr = self.namer, self.namer.config.leak_rate
        u = np.asarray(u, dtype=np.float64)
        pre = self.x @ nm.W.T + (u @ nm.Win.T + nm.bias)
        fx = self._f(pre) if self._f is not None else pre
        self.x = fx if lr == 1.0 else (1.0 - lr) * self.x + lr * fx
        return (nm.features(u[None, :], self.x[None, :]) @ nm.Wout.T)[0]



def judge(env: ICubTableEnv, success: bool) -> str:
    """Why the current command succeeded or failed, in the words of its task's judgement (``env.judge``)."""
    if success:
        return f"{env.goal.action} done and held"
    return env.judge().reason or "not done"


class FrameRenderer:
    """Offscreen JPEG frames of one env's world; shadows on, no multisampling (twice as fast with Mesa)."""

    def __init__(self, env: ICubTableEnv, width: int = FRAME_WIDTH, height: int = FRAME_HEIGHT):
        import mujoco

        model = env.world.model
        samples = model.vis.quality.offsamples
        model.vis.quality.offsamples = 0  # read once, when the GL context is made
        try:
            self.renderer = mujoco.Renderer(model, height=height, width=width)
        finally:
            model.vis.quality.offsamples = samples
        self.env = env

    def jpeg(self, camera: str, quality: int = 82) -> bytes:
        import cv2

        self.renderer.update_scene(self.env.world.data, camera=camera)
        rgb = self.renderer.render()
        ok, buf = cv2.imencode(".jpg", np.ascontiguousarray(rgb[:, :, ::-1]), [cv2.IMWRITE_JPEG_QUALITY, quality])
        if not ok:
            raise RuntimeError("JPEG encoding failed")
        return buf.tobytes()

    def close(self) -> None:
        self.renderer.close()


class LiveEpisode:
    """A stream of commands carried out by the trained actor in one env, named as they unfold.

    ``start`` resets the scene and the arm and gives a first command; ``give``
    gives another without touching the arm; ``step`` runs one control step.
    Not thread-safe: one thread owns it (the GL context of its renderer too).
    """

    def __init__(self, run: Run, retina: RetinaCache):
        self.run, self.cfg, self.retina = run, run.config, retina
        self.env = ICubTableEnv(self.cfg.env)
        self.renderer: FrameRenderer | None = None
        self.scene: Scene | None = None
        self.seed: int | None = None
        self.command: Command | None = None
        self.running = False
        self.obs: np.ndarray | None = None
        self.info: dict = {}
        self.stream: NamerStream | None = None
        self.stream_steps = 0
        self.trace: list[dict] = []
        self.last: dict | None = None

    # -- commands ----------------------------------------------------------
    def _localize(self, cmd: Command) -> dict:
        x = dataset.localizer_input(self.retina(self.scene), self.scene, cmd.word)
        loc = self.run.model.localizer
        tl_out, tl_hid = loc.forward(x), loc.hidden(x)
        true_slot = self.scene.slot_of(cmd.word)
        seen_slot = int(np.argmax(tl_out))
        attended = true_slot if self.cfg.experiment.target_source == "truth" else seen_slot
        return {"tl_out": np.asarray(tl_out, dtype=float).ravel(), "tl_hid": np.asarray(tl_hid, dtype=float).ravel(),
                "true_slot": true_slot, "seen_slot": seen_slot, "code": one_hot(attended, N_SLOTS),
                "attended": attended}

    def preview(self, scene: Scene | None, seed: int) -> dict:
        """The scene and the initial posture of ``seed``, no command running."""
        self.scene = scene if scene is not None else scene_for(seed)
        self.seed = seed
        self.env.reset(seed=component_seed(seed, "act.posture"), options={"scene": self.scene, "action": 0, "slot": 0})
        self.command, self.running, self.stream, self.obs = None, False, None, None
        self.stream_steps, self.trace, self.last = 0, [], None
        return self.describe()

    def start(self, command: Command, scene: Scene | None, seed: int) -> dict:
        """A new episode, as ``act`` starts one: scene (drawn by ``seed`` if None), posture of ``seed``."""
        self.scene = scene if scene is not None else scene_for(seed)
        self.seed = seed
        loc = self._localize(command)
        self.obs, self.info = self.env.reset(
            seed=component_seed(seed, "act.posture"),
            options={"scene": self.scene, "action": command.action_index, "slot": loc["true_slot"],
                     "target_code": loc["code"]})
        self.stream = NamerStream(self.run.model.namer)
        self.stream_steps = 0
        return self._begin(command, loc)

    def give(self, command: Command) -> dict:
        """A new command now; the arm and the objects stay where they are, the namer keeps its state."""
        if self.scene is None:
            raise RuntimeError("give() before start() or preview()")
        loc = self._localize(command)
        self.env.set_command(command.action_index, loc["true_slot"], loc["code"])
        self.obs = self.env.observe()
        if self.stream is None:
            self.stream = NamerStream(self.run.model.namer)
        return self._begin(command, loc)

    def _begin(self, command: Command, loc: dict) -> dict:
        self.command, self.loc = command, loc
        self.trace, self.last, self.running = [], None, True
        self.cmd_start_step = self.stream_steps
        return {"command": str(command), "target_slot": SLOTS[loc["true_slot"]],
                "localizer_slot": SLOTS[loc["seen_slot"]], "attended_slot": SLOTS[loc["attended"]],
                "localizer_output": [float(v) for v in loc["tl_out"]],
                "target_source": self.cfg.experiment.target_source, "stream_step": self.stream_steps,
                "steps_allowed": self.cfg.env.episode_steps}

    # -- stepping ----------------------------------------------------------
    def step(self) -> dict:
        """One control step of the current command; ``done`` when it succeeded or its steps are used up."""
        if not self.running:
            raise RuntimeError("no command is running")
        agent = self.run.model.agent
        al_hid = np.asarray(agent.hidden(self.obs), dtype=float).ravel()
        self.obs, _, terminated, _, self.info = self.env.step(agent.act(self.obs))
        y = self.stream.push(np.concatenate([al_hid, self.loc["tl_hid"]]))
        self.stream_steps += 1
        v, o = int(np.argmax(y[:N_ACTIONS])), int(np.argmax(y[N_ACTIONS:]))
        entry = {"step": len(self.trace), "verb": ACTIONS[v], "verb_value": float(y[v]),
                 "object": OBJECT_WORDS[o], "object_value": float(y[N_ACTIONS + o])}
        self.trace.append(entry)
        done = bool(terminated) or len(self.trace) >= self.cfg.env.episode_steps
        self.last = {**entry, "outputs": [float(u) for u in y], "sentence": f"{entry['verb']} {entry['object']}",
                     "steps": len(self.trace), "stream_step": self.stream_steps,
                     "success": bool(self.info["is_success"]), "distance": float(self.info["hand_to_goal"]),
                     "target_displacement": float(self.info["target_displacement"]),
                     "touch": float(self.info["touch"]), "done": done}
        if done:
            self.running = False
        return self.last

    def halt(self) -> None:
        """The current command is given up (stopped, or replaced by another)."""
        self.running = False

    # -- reading -----------------------------------------------------------
    def result(self) -> dict:
        """The current (or last) command so far, as ``act --json`` writes an episode, and why it ends so."""
        loc, info = self.loc, self.info
        success = self.succeeded()
        result = {
            "command": str(self.command),
            "scene": str(self.scene),
            "seed": self.seed,
            "success": success,
            "steps": len(self.trace),
            "sentence": f"{self.trace[-1]['verb']} {self.trace[-1]['object']}" if self.trace else None,
            "trace": list(self.trace),
            "target_slot": SLOTS[loc["true_slot"]],
            "localizer_slot": SLOTS[loc["seen_slot"]],
            "localizer_output": [float(v) for v in loc["tl_out"]],
            "target_source": self.cfg.experiment.target_source,
            "final_distance": float(info["hand_to_goal"]) if self.trace else None,
            "target_displacement": float(info.get("target_displacement", float("nan"))) if self.trace else None,
        }
        return jsonable(result)

    def succeeded(self) -> bool:
        """Met now: judged as at the end of a window (the stream), or the first-success test."""
        if not self.trace:
            return False
        if self.cfg.protocol.name == "stream":
            return bool(self.env.judge().success)
        return bool(self.info.get("is_success", False))

    def reason(self) -> str:
        return judge(self.env, self.succeeded())

    def describe(self) -> dict:
        return {"scene": str(self.scene), "seed": self.seed, "slots": list(SLOTS),
                "objects": [f"{c} {s}" for c, s in zip(self.scene.colors, self.scene.shapes)]}

    def frame(self, camera: str) -> bytes:
        if self.renderer is None:
            self.renderer = FrameRenderer(self.env)
        return self.renderer.jpeg(camera)

    def close(self) -> None:
        if self.renderer is not None:
            self.renderer.close()
            self.renderer = None
        self.env.close()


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
        self.retina = RetinaCache(run.config.vision)
        self.connections = 0
        self.running = 0
        self.episodes = 0
        self.act_slots = asyncio.Semaphore(MAX_ACT_REQUESTS)

    def info(self) -> dict:
        cfg = self.run.config
        return {
            "run": self.run.path.name,
            "seed": cfg.seed,
            "verbs": list(ACTIONS),
            "object_words": list(OBJECT_WORDS),
            "commands": [str(c) for c in all_commands()],
            "scenes": [str(s) for s in all_scenes()],
            "units": list(SENTENCE_UNITS),
            "slots": list(SLOTS),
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
            msg["command"] = parse_command(msg.get("command"))
        if kind in ("go", "change", "chain", "preview"):
            msg["scene"] = parse_scene(msg.get("scene"))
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
            command = str(parse_command(body.get("command")))
            scene = parse_scene(body.get("scene"))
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
