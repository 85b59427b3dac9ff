"""One task per action word, in a registry: ``get_task("push")``.

Each task (``point.py``, ``touch.py``, ``push.py``, ``pull.py``) owns its goal, distance,
reward terms, success test and window-end judgement (``base.Task``).  A run's
verbs (``world.actions``) each need a registered task; a module named in
``world.task_modules`` is imported first, so it can ``register`` more.
"""

from actionwords.tasks.base import EpisodeMemory, Goal, Snapshot, Task, Verdict, get_task, register, registered
from actionwords.tasks import point, pull, push, touch  # noqa: F401  (each registers its task)

__all__ = ["EpisodeMemory", "Goal", "Snapshot", "Task", "Verdict", "get_task", "register", "registered"]
