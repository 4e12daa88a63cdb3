"""One `Registry` type, and the three registries of the benchmark: algorithms, humans, tasks.

Inside the package an entry registers itself with the decorator (or `add` for many generated
entries); a third-party package registers through an entry point of its distribution, in the
group named by the registry, for example in its pyproject.toml:

    [project.entry-points."benchsuite.algorithms"]
    my_algo = "my_package.algo:MyAlgorithm"

Built-in modules and entry points load on the first lookup, so importing the registry is cheap.
"""

import importlib
from collections.abc import Callable, Iterator
from importlib.metadata import entry_points
from typing import Any

from benchsuite.errors import UnknownName


class Registry:
    """Names to objects (classes or instances), filled by decorators, `add` and entry points."""

    def __init__(self, kind: str, group: str, builtin_modules: tuple[str, ...] = ()):
        self.kind = kind
        self.group = group
        self._builtin_modules = builtin_modules
        self._entries: dict[str, Any] = {}
        self._origins: dict[str, str] = {}
        self._loaded = False

    def register(self, name: str) -> Callable[[Any], Any]:
        """Decorator: `@ALGORITHMS.register("pvp")` above a class or function."""

        def decorate(obj: Any) -> Any:
            self.add(name, obj)
            return obj

        return decorate

    def add(self, name: str, obj: Any, origin: str = "benchsuite") -> None:
        if name in self._entries and self._entries[name] is not obj:
            raise ValueError(
                f"{self.kind} {name!r} is registered twice "
                f"(by {self._origins[name]} and by {origin})"
            )
        self._entries[name] = obj
        self._origins[name] = origin

    def get(self, name: str) -> Any:
        self._load()
        try:
            return self._entries[name]
        except KeyError:
            raise UnknownName(self.kind, name, self._entries) from None

    def origin(self, name: str) -> str:
        """Which distribution registered `name`: "benchsuite" or a plugin's name."""
        self._load()
        return self._origins[name]

    def names(self) -> list[str]:
        self._load()
        return sorted(self._entries)

    def __contains__(self, name: str) -> bool:
        self._load()
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def _load(self) -> None:
        if self._loaded:
            return
        self._loaded = True
        for module in self._builtin_modules:
            importlib.import_module(module)
        for point in entry_points(group=self.group):
            origin = point.dist.name if point.dist else point.value
            self.add(point.name, point.load(), origin=origin)


ALGORITHMS = Registry(
    "algorithm", "benchsuite.algorithms", builtin_modules=("benchsuite.algorithms",)
)
HUMANS = Registry(
    "human", "benchsuite.humans", builtin_modules=("benchsuite.humans", "benchsuite.datasets.human")
)
TASKS = Registry(
    "task",
    "benchsuite.tasks",
    builtin_modules=("benchsuite.tasks.metaworld", "benchsuite.tasks.metadrive"),
)
