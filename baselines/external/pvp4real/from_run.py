"""One PVP4Real run of the authors' code (shared/external/pvp4real-reference) as a curve file.

    python baselines/external/pvp4real/from_run.py TRIAL_DIR OUT.csv

TRIAL_DIR holds the wrapper's `eval_summary.csv` (one row per evaluation) and, where kept,
`train_episodes.csv` (one row per training episode). Each output row is an evaluation:
`env_steps`, the agent's `success` on the 10 held-out scenarios, `route_completion`,
`crash`, `out_of_road`, `episode_length`; the driver's cumulative `human_steps` and its share of
the steps since the previous row (`intervention_rate`); the success of the training episodes
that ended since then (`train_success`, empty without `train_episodes.csv`); `wall_s`.
"""

import csv
import sys
from pathlib import Path

COLUMNS = (
    "env_steps",
    "success",
    "route_completion",
    "crash",
    "out_of_road",
    "episode_length",
    "human_steps",
    "intervention_rate",
    "train_success",
    "wall_s",
)


def rows(trial: Path) -> list[dict]:
    evaluations = list(csv.DictReader((trial / "eval_summary.csv").open()))
    episodes_file = trial / "train_episodes.csv"
    episodes = list(csv.DictReader(episodes_file.open())) if episodes_file.is_file() else None
    out, previous_steps, previous_human = [], 0, 0
    for row in evaluations:
        steps, human = int(row["num_timesteps"]), int(row["train_total_takeover_count"])
        train_success = ""
        if episodes is not None:
            ended = [e for e in episodes if previous_steps < int(e["num_timesteps"]) <= steps]
            if ended:
                train_success = sum(float(e["arrive_dest"]) for e in ended) / len(ended)
        out.append(
            {
                "env_steps": steps,
                "success": float(row["success_rate"]),
                "route_completion": float(row["route_completion"]),
                "crash": float(row["crash"]),
                "out_of_road": float(row["out_of_road"]),
                "episode_length": float(row["mean_ep_length"]),
                "human_steps": human,
                "intervention_rate": (human - previous_human) / (steps - previous_steps),
                "train_success": train_success,
                "wall_s": float(row["wall_s"]),
            }
        )
        previous_steps, previous_human = steps, human
    return out


if __name__ == "__main__":
    trial, target = Path(sys.argv[1]), Path(sys.argv[2])
    with target.open("w", newline="") as file:
        writer = csv.DictWriter(file, COLUMNS)
        writer.writeheader()
        writer.writerows(rows(trial))
