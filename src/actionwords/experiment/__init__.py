"""The whole model end to end: train the three modules in order, evaluate them, keep a run folder.

Order (Farkas 2011):

1. **Target localizer.** Render the 36 scenes once (``dataset.build``), split the
   216 inputs by a seeded permutation (144 train / 72 test), train the MLP
   (600 epochs), measure train and test accuracy and which inputs it gets wrong.
2. **Action learner.** CACLA on ``ICubTableEnv`` from random postures, over
   ``cacla.training_plan``.  Each training episode has a command word, drawn
   (seeded) between the colour word and the shape word of the object in the
   target slot; with ``experiment.target_source = "localizer"`` the actor's
   TGT-POSITION is the one-hot of the trained localizer's answer for (scene
   image, word), the paper's full pipeline; with ``"truth"`` it is the true slot.
   With ``experiment.train_goal = "attended"`` (default) the episode's reward is
   about the object at the position the actor is given (where the localizer's
   answer is wrong, the robot learns to act where it was told, not elsewhere);
   ``"word"`` keeps the word's own object as the goal.
3. **Evaluation** of the greedy actor from unseen initial postures (its own
   random streams): success by action, by slot and overall, with the true target
   position and with the localizer's; the held-out-pairs actor and the
   changed-command experiment when enabled.
4. **Namer.** Greedy episodes of the trained actor over all 18 commands; at every
   step the input is ``[AL-HID (40), TL-HID (50)]`` (TL-HID of (scene, word),
   the same at every step) and the target the command's sentence code; the
   readout is fitted by pseudo-inverse and tested on new episodes.  A namer with
   the other activation (tanh vs linear) is fitted on the same episodes.

Every random stream is ``seeding.component_rng(config.seed, name)``; evaluation
streams use the evaluation seed (default: the run's seed), so ``evaluate DIR``
reproduces ``metrics.json`` and ``evaluate DIR --seed N`` draws new postures.

A run folder is written atomically: everything goes into ``<out>.partial-XXXX``
beside the target, which is renamed to ``<out>`` only once the ``COMPLETE``
marker is in it, so an interrupted run leaves nothing that looks finished.

The stages, one module each:

- ``commands``: the localizer's answers by (scene, word), the command word of
  each episode, the plans of evaluation and namer episodes;
- ``train``: ``train_run`` (steps 1, 2 and 4 above, then the evaluation) and ``train_actor``;
- ``evaluate``: ``measure`` (step 3 and the namer's test) and ``evaluate_run``;
- ``act``: commands in one scene (a chain on the command stream, or a changed
  command), named step by step; ``video``: its video over the robot's shoulder;
- ``runs``: the trained networks of a run folder (``load_run``), old run configs;
- ``folder``: what a finished run folder is (read by ``report`` too, without the world);
- ``jobs``: the stages that do not wait on each other (the two actors, the parts of the
  evaluation, the namer beside them) in worker processes, ``train --jobs``;
- ``sweep``: many seeds in parallel processes, and their summary.
"""
