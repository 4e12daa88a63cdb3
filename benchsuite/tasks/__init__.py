"""Task families. A task makes seeded training envs, fixed evaluation goals and its expert."""

from benchsuite.tasks.base import Expert, Task

__all__ = ["Expert", "Task"]
