"""One browser tab's robot for ``actionwords serve``: a live episode stepped on request, its namer and its view.

``LiveEpisode`` runs the trained networks step by step as ``act`` does (the same
seeded scene and posture, the localizer's answer from the scene's eye image), so
an episode left alone ends with ``act``'s result; commands can change or chain
without resetting the arm.  ``NamerStream`` feeds the namer one step at a time,
``FrameRenderer`` draws the view, ``RetinaCache`` keeps the eye images.

An episode starts as ``act`` starts one (the same scene for a seed, the same
posture, the localizer's answer from the scene's eye image at rest), so a
``go`` with a scene and a seed, left alone, ends with the same result as
``act`` with that scene and seed.  Every command, the first one, a changed
one or a chained one, gets up to ``env.episode_steps`` steps from the moment
it is given, and ends at the first step at which it succeeds
(with ``env.terminate_on_success``; under the command stream it runs its window and is judged
at its end).  The namer hears one stream: its reservoir
is not reset when the command changes, only when ``go`` resets the arm.
"""

from __future__ import annotations

from actionwords.experiment.runs import Run
from actionwords.jsonio import jsonable

import concurrent.futures
from typing import Any

import numpy as np

from actionwords import dataset
from actionwords.checks import is_int
from actionwords.lexicon import (
    DEFAULT_VOCABULARY,
    Command,
    Scene,
    Vocabulary,
    one_hot,
)
from actionwords.seeding import component_rng, component_seed
from actionwords.vision import retina_image
from actionwords.world.env import ICubTableEnv

#: the size of the streamed view
FRAME_WIDTH, FRAME_HEIGHT = 480, 360
SEED_LIMIT = 2**32




def scene_for(seed: int, vocab: Vocabulary = DEFAULT_VOCABULARY) -> Scene:
    """The scene ``act`` draws for ``seed`` when it is given none (of ``vocab``'s table)."""
    return vocab.scene_at(int(component_rng(seed, "act.scene").integers(vocab.n_scenes)))


def check_seed(seed: Any) -> int:
    if not is_int(seed) or not 0 <= int(seed) < SEED_LIMIT:
        raise ValueError(f"seed {seed!r} must be an integer in [0, 2**32)")
    return int(seed)


def parse_scene(text: Any, vocab: Vocabulary = DEFAULT_VOCABULARY) -> Scene | None:
    """A scene's text, or None / "" / "random" for the one the seed draws."""
    if text is None or (isinstance(text, str) and text.strip().lower() in ("", "random")):
        return None
    if not isinstance(text, str):
        raise ValueError(f"scene {text!r} must be text like 'red ball, green block, blue cylinder' or 'random'")
    return vocab.parse_scene(text)


def parse_command(text: Any, vocab: Vocabulary = DEFAULT_VOCABULARY) -> Command:
    """A command of ``vocab``'s verbs (the run's)."""
    if not isinstance(text, str):
        raise ValueError(f"command {text!r} must be text like 'push red'")
    return vocab.parse(text)


class RetinaCache:
    """The localizer's IMAGE of each scene (the eye camera's retina image, arm at rest), rendered once.

    As ``dataset.build`` renders them, by one world and one camera, which live in a thread of their own.
    """

    def __init__(self, vision, layout=None):
        self.vision, self.layout = vision, layout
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

                self._world = TableWorld() if self.layout is None else TableWorld(layout=self.layout)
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
        """x(t) = (1 - lr) x(t-1) + lr f(W x(t-1) + Win u(t) + b); returns y(t) (one value per sentence unit)."""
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
        self.env = ICubTableEnv(self.cfg.env, vocab=run.model.vocab)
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
                "true_slot": true_slot, "seen_slot": seen_slot,
                "code": one_hot(attended, self.run.model.vocab.n_slots),
                "attended": attended}

    def preview(self, scene: Scene | None, seed: int) -> dict:
        """The scene and the initial posture of ``seed``, no command running."""
        self.scene = scene if scene is not None else scene_for(seed, self.run.model.vocab)
        self.seed = seed
        self.env.reset(seed=component_seed(seed, "act.posture"), options={"scene": self.scene, "action": 0, "slot": 0})
        self.command, self.running, self.stream, self.obs = None, False, None, None
        self.stream_steps, self.trace, self.last = 0, [], None
        return self.describe()

    def start(self, command: Command, scene: Scene | None, seed: int) -> dict:
        """A new episode, as ``act`` starts one: scene (drawn by ``seed`` if None), posture of ``seed``."""
        self.scene = scene if scene is not None else scene_for(seed, self.run.model.vocab)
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
        slots = self.run.model.vocab.slots
        return {"command": str(command), "target_slot": slots[loc["true_slot"]],
                "localizer_slot": slots[loc["seen_slot"]], "attended_slot": slots[loc["attended"]],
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
        vocab = self.run.model.namer.vocab
        n = vocab.n_actions
        v, o = int(np.argmax(y[:n])), int(np.argmax(y[n:]))
        entry = {"step": len(self.trace), "verb": vocab.actions[v], "verb_value": float(y[v]),
                 "object": vocab.object_words[o], "object_value": float(y[n + o])}
        if "stage" in self.info:  # staged goals: the stage the command is in after the step, as act's trace has it
            entry["stage"] = self.info["stage"]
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
            "target_slot": self.run.model.vocab.slots[loc["true_slot"]],
            "localizer_slot": self.run.model.vocab.slots[loc["seen_slot"]],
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
        return {"scene": str(self.scene), "seed": self.seed, "slots": list(self.run.model.vocab.slots),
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
