"""What the plots need from the evaluation episodes, in plain arrays (``trajectories.npz``)."""

from __future__ import annotations

import numpy as np



def trajectory_records(results: list[dict], words: list[str], per_action: int, env, scenes) -> dict:
    """A few hand trajectories per action of the env's verbs (round-robin over slots) for the plots."""
    chosen, n_slots = [], env.vocab.n_slots
    for a in range(env.vocab.n_actions):
        by_slot = {s: [i for i, r in enumerate(results) if r["action"] == a and r["slot"] == s]
                   for s in range(n_slots)}
        for j in range(per_action):
            pool = by_slot[j % n_slots]
            if j // n_slots < len(pool):
                chosen.append(pool[j // n_slots])
    T = max((len(results[i]["hand"]) for i in chosen), default=1)
    hand = np.full((len(chosen), T, 3), np.nan)
    for k, i in enumerate(chosen):
        hand[k, :len(results[i]["hand"])] = results[i]["hand"]
    return {
        "hand": hand,
        "action": np.array([results[i]["action"] for i in chosen], dtype=int),
        "slot": np.array([results[i]["slot"] for i in chosen], dtype=int),
        "success": np.array([results[i]["success"] for i in chosen], dtype=bool),
        "word": np.array([words[i] for i in chosen], dtype=str),
        "scene": np.array([str(scenes[results[i]["scene"]]) for i in chosen], dtype=str),
        "slot_xy": np.asarray(env.world.slot_xy, dtype=float),
        "table_height": np.array(float(env.world.table_height)),
    }
