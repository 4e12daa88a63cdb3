"""Where datasets live and how they are written and read.

A dataset of task T is the Minari dataset `T/NAME-vN` (for example `reach-v3/pvp-imperfect-v0`)
under the datasets folder: `RESULTS/datasets/` (`--results`), or `$BENCHSUITE_DATASETS`
when set. Its Minari metadata carries a `benchsuite` entry: the task, the collecting algorithm,
the simulated human's full config, seed, budget, the collection run's compliance figures and
curve, the package versions, and the content hash of its arrays. Reading a dataset recomputes
that hash, so a changed or damaged file is an error, never silently different data.
"""

import contextlib
import functools
import hashlib
import json
import os
import re
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from benchsuite.errors import BadInput
from benchsuite.files import owner_gone, this_process
from benchsuite.recording import RECORD_FIELDS, stored_name

DATASETS_VARIABLE = "BENCHSUITE_DATASETS"
NAME_PATTERN = r"^[A-Za-z0-9][-_A-Za-z0-9]*-v[0-9]+$"
"""A dataset's name within its task: words and dashes, then its version (`pvp-imperfect-v0`)."""


def datasets_root(results: Path | str | None = None) -> Path:
    """$BENCHSUITE_DATASETS if set, else RESULTS/datasets (`results` default: ./results)."""
    configured = os.environ.get(DATASETS_VARIABLE)
    if configured:
        return Path(configured).resolve()
    return (Path(results or "results") / "datasets").resolve()


def use_root(root: Path):
    """Context: `root` is the datasets folder of this process and of the workers it starts."""
    return _environment(DATASETS_VARIABLE, str(root))


def dataset_id(task: str, name: str) -> str:
    if not re.match(NAME_PATTERN, name):
        raise BadInput(f"dataset name {name!r}: expected words and dashes, then -vN (pvp-v0)")
    return f"{task}/{name}"


def first_free_name(task: str, stem: str, root: Path) -> str:
    """STEM-vN for the first N that no dataset of `task` under `root` holds."""
    version = 0
    while dataset_dir(dataset_id(task, f"{stem}-v{version}"), root).exists():
        version += 1
    return f"{stem}-v{version}"


def dataset_dir(identifier: str, root: Path | None = None) -> Path:
    task, _, name = identifier.partition("/")
    if not re.match(r"^[A-Za-z0-9][-_A-Za-z0-9]*$", task) or not re.match(NAME_PATTERN, name):
        raise BadInput(f"dataset {identifier!r}: expected TASK/NAME-vN (reach-v3/pvp-v0)")
    return (root or datasets_root()) / identifier


@dataclass
class Dataset:
    """A dataset's steps as flat arrays in step order (one row per env step), with where each
    episode ends, each episode's goal, and the benchsuite metadata."""

    id: str
    metadata: dict
    arrays: dict[str, np.ndarray]
    goals: list[np.ndarray | None] = field(default_factory=list)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.arrays[name]

    def __len__(self) -> int:
        return len(self.arrays["rewards"])

    @property
    def task(self) -> str:
        return self.metadata["task"]

    @property
    def human_steps(self) -> int:
        return int(self.arrays["takeover"].sum())


ARRAY_FIELDS = (
    "obs",
    "next_obs",
    "actions",
    "rewards",
    "terminations",
    "truncations",
    "episode_end",
    "t",
    *RECORD_FIELDS,
)


def content_hash(arrays: dict[str, np.ndarray], goals: list, human: dict) -> str:
    """SHA-256 over what a run on the dataset depends on: every array, each episode's goal
    and the recorded human's config (its intention rule judges the online proposals)."""
    digest = hashlib.sha256(json.dumps(human, sort_keys=True).encode())
    for goal in goals:
        digest.update(b"goal:" + (b"none" if goal is None else np.asarray(goal).tobytes()))
    for name in ARRAY_FIELDS:
        array = np.ascontiguousarray(arrays[name])
        digest.update(f"{stored_name(name)}:{array.dtype.str}:{array.shape}".encode())
        digest.update(array.tobytes())
    return digest.hexdigest()


@contextlib.contextmanager
def _environment(name: str, value: str):
    """The environment variable `name` set to `value` inside the block, as it was after."""
    before = os.environ.get(name)
    os.environ[name] = value
    try:
        yield
    finally:
        if before is None:
            del os.environ[name]
        else:
            os.environ[name] = before


def write_dataset(
    identifier: str, episodes: list, env_spec, metadata: dict, root: Path, replace: bool = False
) -> Dataset:
    """Writes `episodes` (Minari episode buffers) as dataset `identifier`, adds the content hash
    to `metadata` and stores it; returns the dataset as read back. The dataset appears under
    its final name only once complete (a killed collection leaves no dataset behind)."""
    import minari

    final = dataset_dir(identifier, root)
    if final.exists() and not replace:
        raise BadInput(f"dataset {identifier} already exists in {root} (--force replaces it)")
    check_metadata(identifier, metadata)
    owner = this_process()
    staging_root = root / ".staging" / f"{owner['host']}-{owner['pid']}"
    _remove_stale_staging(root / ".staging")
    shutil.rmtree(staging_root, ignore_errors=True)
    staging_root.mkdir(parents=True)
    try:
        with _environment("MINARI_DATASETS_PATH", str(staging_root)):  # where Minari writes
            written = minari.create_dataset_from_buffers(
                identifier,
                episodes,
                env=env_spec,
                eval_env=env_spec,
                algorithm_name=metadata["algorithm"]["algo"],
                author=_author(metadata),
                author_email="none",
                code_permalink="benchsuite teleop"
                if "person" in metadata
                else "benchsuite collect",
                description=metadata["description"],
                data_format="hdf5",
                jpeg_encoding=False,
            )
        dataset = _from_minari(identifier, written, metadata)
        metadata = {**metadata, "content_hash": _hash_of(dataset)}
        written.storage.update_metadata({"benchsuite": metadata})
        final.parent.mkdir(parents=True, exist_ok=True)
        if final.exists():  # moved aside first: the old dataset stays whole until replaced
            os.replace(final, staging_root / "replaced")
        os.replace(staging_root / identifier, final)
        namespace_file = final.parent / "namespace_metadata.json"  # for Minari's own listing
        if not namespace_file.exists():
            shutil.copy(
                staging_root / identifier.split("/")[0] / namespace_file.name, namespace_file
            )
    finally:
        shutil.rmtree(staging_root, ignore_errors=True)
        with contextlib.suppress(OSError):
            staging_root.parent.rmdir()  # the last collection to finish removes the folder
    return read_dataset(identifier, root)


METADATA_KEYS = ("description", "task", "algorithm", "human", "seed", "budget", "compliance")
"""What the benchsuite metadata of a dataset holds at least (and `content_hash` once written)."""


def _author(metadata: dict) -> str:
    """Minari's author: the person of a teleoperated dataset, else the simulated human."""
    person = metadata.get("person")
    return (
        f"{person['name']} (a person, benchsuite teleop)"
        if person
        else "benchsuite simulated human"
    )


def check_metadata(identifier: str, metadata, keys: tuple[str, ...] = METADATA_KEYS) -> None:
    absent = [key for key in keys if not isinstance(metadata, dict) or key not in metadata]
    if absent:
        raise BadInput(
            f"dataset {identifier}: its benchsuite metadata lacks {', '.join(absent)} "
            "(not a dataset written by benchsuite collect?)"
        )


def _remove_stale_staging(staging: Path) -> None:
    """Removes what collections killed half-way on this host left in the staging folder."""
    for folder in staging.glob("*-*") if staging.is_dir() else ():
        host, _, pid = folder.name.rpartition("-")
        if pid.isdigit() and owner_gone({"host": host, "pid": int(pid)}):
            shutil.rmtree(folder, ignore_errors=True)


def read_dataset(
    identifier: str, root: Path | None = None, expected_hash: str | None = None
) -> Dataset:
    """The dataset `identifier`, its content checked against its recorded hash (and against
    `expected_hash` when given: the hash a run was planned with)."""
    import minari

    root = root or datasets_root()
    folder = dataset_dir(identifier, root)
    if not (folder / "data" / "metadata.json").is_file():
        known = ", ".join(list_datasets(root)) or "none"
        raise BadInput(
            f"dataset {identifier} not found in {root} (datasets there: {known}); collect it "
            "with `benchsuite collect` or a suite's `datasets:` section"
        )
    try:
        stored = minari.MinariDataset(folder / "data")
        metadata = stored.storage.metadata.get("benchsuite")
        check_metadata(identifier, metadata, (*METADATA_KEYS, "content_hash"))
        dataset = _from_minari(identifier, stored, metadata)
    except BadInput:
        raise
    except Exception as error:
        raise BadInput(f"dataset {identifier} in {folder} is unreadable: {error}") from None
    actual = _hash_of(dataset)
    if actual != metadata["content_hash"]:
        raise BadInput(
            f"dataset {identifier} in {folder} is corrupt: its content hash is {actual[:12]}, "
            f"its metadata records {metadata['content_hash'][:12]}; collect it again (--force)"
        )
    if expected_hash is not None and actual != expected_hash:
        raise BadInput(
            f"dataset {identifier} has content hash {actual[:12]}, not the {expected_hash[:12]} "
            "its run was planned with (or its suite pins): it was collected again since"
        )
    return dataset


def _hash_of(dataset: Dataset) -> str:
    return content_hash(dataset.arrays, dataset.goals, dataset.metadata["human"])


def _from_minari(identifier: str, stored, metadata: dict) -> Dataset:
    columns: dict[str, list] = {name: [] for name in ARRAY_FIELDS}
    goals = []
    """The Dataset of a Minari dataset `stored`, with its benchsuite `metadata`."""
    episodes = list(stored.iterate_episodes())
    if not episodes:
        raise ValueError("it holds no episodes")
    for episode, attributes in zip(
        episodes, stored.storage.get_episode_metadata(range(len(episodes))), strict=True
    ):
        steps = len(episode)
        columns["obs"].append(episode.observations[:-1])
        columns["next_obs"].append(episode.observations[1:])
        columns["actions"].append(episode.actions)
        columns["rewards"].append(episode.rewards)
        columns["terminations"].append(episode.terminations)
        columns["truncations"].append(episode.truncations)
        # A completed episode ends at its last step; one the budget cut short does not end.
        cut = bool(episode.infos["budget_cut"][-1])
        columns["episode_end"].append((np.arange(steps) == steps - 1) & (not cut))
        columns["t"].append(np.arange(steps))
        for name in RECORD_FIELDS:
            columns[name].append(episode.infos[stored_name(name)][1:])  # the first is the reset's
        goal = attributes.get("options", {}).get("goal")
        goals.append(None if goal is None else np.asarray(goal))
    arrays = {name: np.concatenate(parts) for name, parts in columns.items()}
    for name, dtype in (*RECORD_FIELDS.items(), ("terminations", bool), ("truncations", bool)):
        arrays[name] = arrays[name].astype(dtype)
    arrays["actions"] = arrays["actions"].astype(np.float32)
    arrays["rewards"] = arrays["rewards"].astype(np.float64)
    return Dataset(identifier, metadata, arrays, goals)


def verified_hash(identifier: str, root: Path | None = None) -> str:
    """The content hash of a dataset, read and checked once per process while its files
    stay unchanged (planning asks for it once per run)."""
    root = root or datasets_root()
    folder = dataset_dir(identifier, root) / "data"
    stamps = tuple(
        (path.name, path.stat().st_mtime_ns, path.stat().st_size)
        for path in sorted(folder.glob("*"))
        if path.is_file()
    )
    return _verified_hash(identifier, str(root), stamps)


@functools.lru_cache(maxsize=64)
def _verified_hash(identifier: str, root: str, stamps: tuple) -> str:
    return read_dataset(identifier, Path(root)).metadata["content_hash"]


def list_datasets(root: Path | None = None) -> list[str]:
    root = root or datasets_root()
    if not root.is_dir():
        return []
    return sorted(
        str(path.parent.parent.relative_to(root)) for path in root.glob("*/*/data/metadata.json")
    )


def read_metadata(identifier: str, root: Path | None = None) -> dict:
    """The benchsuite metadata of a dataset, without reading its arrays."""
    path = dataset_dir(identifier, root) / "data" / "metadata.json"
    try:
        metadata = json.loads(path.read_text()).get("benchsuite")
    except (OSError, ValueError, AttributeError):
        raise BadInput(f"dataset {identifier}: no readable metadata at {path}") from None
    check_metadata(identifier, metadata, (*METADATA_KEYS, "content_hash"))
    return metadata
