"""TensorBoard event files of a run, beside its CSVs: `tensorboard --logdir RESULTS` shows
every run of every suite, one TensorBoard run per run folder.

Written when the run ends, from the same rows as curve.csv (`eval/COLUMN`) and train.csv
(`train/COLUMN`), each against the env steps of its row; empty cells are left out. The
folder is rewritten whole each time, so a run trained again has no stale events."""

import shutil
from pathlib import Path

from benchsuite.records import CurvePoint

EVENTS_FOLDER = "tensorboard"


def write_events(run_dir: Path, curve: list[CurvePoint], train_log: list[dict]) -> Path:
    """Writes the run's curve and training log as scalars to RUN_DIR/tensorboard/."""
    from torch.utils.tensorboard import SummaryWriter  # about 0.3 s once torch is imported

    folder = run_dir / EVENTS_FOLDER
    shutil.rmtree(folder, ignore_errors=True)
    writer = SummaryWriter(log_dir=str(folder))
    try:
        for prefix, rows in (("eval", [point.row() for point in curve]), ("train", train_log)):
            for row in rows:
                step = int(row["env_steps"])
                for key, value in row.items():
                    if key != "env_steps" and isinstance(value, int | float):
                        writer.add_scalar(f"{prefix}/{key}", value, global_step=step)
    finally:
        writer.close()
    return folder
