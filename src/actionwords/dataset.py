"""The localizer's data set: every scene x every target word (36 x 6 = 216 inputs on the paper's table).

Each input is ``[IMAGE (1200) | COLOR (9) | TARGET (6)]`` = 1215 values on the paper's table
(``input_size``: 1200 + slots x colours + object words on another):

- IMAGE: the eye camera's picture of the scene with the arm at rest, through
  ``vision.retina_image`` (60 x 20 edges in [0, 1]), flattened row by row;
- COLOR: one-hot colour of the object in each slot (``Scene.color_code``);
- TARGET: one-hot target word (``Command.target_code``; 3 colours, 3 shapes).

The output is the one-hot slot of the object the word refers to.  Rendering is
the slow part, so each scene is rendered once per ``build`` and the images are
reused for its words.  The scenes are the run's (``Config.scenes``), the words
those of the scenes' vocabulary.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from actionwords.lexicon import (
    COLORS,
    DEFAULT_VOCABULARY,
    N_OBJECT_WORDS,
    N_SLOTS,
    Scene,
    Vocabulary,
    all_scenes,
    one_hot,
)
from actionwords.vision import VisionConfig, retina_image
from actionwords.world.physics import REST_POSTURE, TableWorld

N_IMAGE = 1200
N_INPUT = N_IMAGE + len(COLORS) * N_SLOTS + N_OBJECT_WORDS  # 1215: image, a colour one-hot per slot, the word


def input_size(vocab: Vocabulary = DEFAULT_VOCABULARY) -> int:
    """The localizer's inputs on ``vocab``'s table: the image, a colour one-hot per slot, the word."""
    return N_IMAGE + len(vocab.colors) * vocab.n_slots + vocab.n_object_words


@dataclass
class LocalizerData:
    """X (216, 1215), Y (216, 3) one-hot slots, and what each row is (sizes of the paper's table)."""

    X: np.ndarray
    Y: np.ndarray
    scene_index: np.ndarray  # (216,) index into ``scenes``
    word_index: np.ndarray  # (216,) index into the vocabulary's object words
    slot: np.ndarray  # (216,) true slot
    scenes: list[Scene]
    images: np.ndarray  # (36, 20, 60) retina images, one per scene
    rgb: np.ndarray  # (36, H, W, 3) the camera pictures

    @property
    def vocab(self) -> Vocabulary:
        return self.scenes[0].vocab

    def split(self, rng: np.random.Generator, n_train: int = 144) -> tuple[np.ndarray, np.ndarray]:
        """A seeded permutation: the first ``n_train`` indices train, the rest test."""
        order = rng.permutation(len(self.X))
        return np.sort(order[:n_train]), np.sort(order[n_train:])


def localizer_input(image: np.ndarray, scene: Scene, word: str) -> np.ndarray:
    """One input (1215 values on the paper's table): flattened retina image, COLOR code, TARGET word."""
    words = scene.vocab.object_words
    return np.concatenate([np.asarray(image, dtype=float).ravel(), scene.color_code(),
                           one_hot(words.index(word), len(words))])


def render_scene(world: TableWorld, camera, scene: Scene) -> np.ndarray:
    """The eye camera's RGB picture of ``scene`` with the arm at rest."""
    world.reset(scene, REST_POSTURE)
    return camera.render(world.data, "eye")


def build(vision: VisionConfig = VisionConfig(), scenes: list[Scene] | None = None,
          progress=None) -> LocalizerData:
    """Render every scene once and assemble the inputs (``progress``: optional callable per scene).

    ``scenes``: default the 36 of the paper's table; all of one table (their vocabulary's).
    """
    from actionwords.world.camera import Camera

    scenes = list(scenes or all_scenes())
    vocab = scenes[0].vocab
    world = TableWorld(layout=vocab.layout)
    camera = Camera(world.model)
    try:
        rgb = []
        for scene in scenes:
            rgb.append(render_scene(world, camera, scene))
            if progress is not None:
                progress()
    finally:
        camera.close()
    rgb = np.stack(rgb)
    images = np.stack([retina_image(img, vision) for img in rgb])
    X, Y, si, wi, sl = [], [], [], [], []
    for i, scene in enumerate(scenes):
        for w, word in enumerate(vocab.object_words):
            X.append(localizer_input(images[i], scene, word))
            slot = scene.slot_of(word)
            Y.append(one_hot(slot, vocab.n_slots))
            si.append(i)
            wi.append(w)
            sl.append(slot)
    return LocalizerData(np.array(X), np.array(Y), np.array(si), np.array(wi), np.array(sl), scenes, images, rgb)
