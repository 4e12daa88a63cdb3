"""One `Registry` type, and the three registries of the benchmark: algorithms, humans, tasks.

An entry states its name once, where it is defined: an algorithm in its config's `algo`
default, a human in its config's `model` default, a task in its `name`. Inside the package
an entry registers itself with the bare decorator `@ALGORITHMS.register` (or `add` for many
generated entries); a third-party package registers through an entry point of its
distribution, in the group named by the registry, for example in its pyproject.toml:

    [project.entry-points."benchsuite.algorithms"]
    my_algo = "my_package.algo:MyAlgorithm"

An entry point's name must be the name its object states. Built-in modules and entry points
load on the first lookup, so importing the registry is cheap.
"""

import importlib
from collections.abc import Callable, Iterator
from importlib.metadata import entry_points
from typing import Any

from benchsuite.errors import BadInput, UnknownName


class Registry:
    """Names to objects (classes or instances), filled by decorators, `add` and entry points;
    `name_of` reads the name an object states."""

    def __init__(
        self,
        kind: str,
        group: str,
        name_of: Callable[[Any], str],
        builtin_modules: tuple[str, ...] = (),
    ):
        self.kind = kind
        self.group = group
        self.name_of = name_of
        self._builtin_modules = builtin_modules
        self._entries: dict[str, Any] = {}
        self._origins: dict[str, str] = {}
        self._loaded = False

    def register(self, obj: Any) -> Any:
        """Decorator: `@ALGORITHMS.register` above a class; hands the class back unchanged."""
        self.add(obj)
        return obj

    def add(self, obj: Any, origin: str = "benchsuite") -> None:
        name = self.name_of(obj)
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
            obj = point.load()
            if self.name_of(obj) != point.name:  # the user's install: bad input, exit 2
                raise BadInput(
                    f"{origin}'s entry point {point.name!r} in {self.group} loads a {self.kind} "
                    f"named {self.name_of(obj)!r}: give the entry point that name"
                )
            self.add(obj, origin=origin)


def config_default(key: str) -> Callable[[Any], str]:
    """The name a class states as its pydantic `Config`'s default for `key`."""

    def name_of(cls: Any) -> str:
        return cls.Config.model_fields[key].default

    return name_of


ALGORITHMS = Registry(
    "algorithm",
    "benchsuite.algorithms",
    config_default("algo"),
    builtin_modules=("benchsuite.algorithms",),
)
HUMANS = Registry(
    "human",
    "benchsuite.humans",
    config_default("model"),
    builtin_modules=("benchsuite.humans", "benchsuite.datasets.human"),
)
TASKS = Registry(
    "task",
    "benchsuite.tasks",
    lambda task: task.name,
    builtin_modules=("benchsuite.tasks.metaworld", "benchsuite.tasks.metadrive"),
)
