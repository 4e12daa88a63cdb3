"""The typed records: summary.json and curve.csv keep their form through RunSummary and
CurvePoint, and the committed runs, older schemas included, load."""

import json
from pathlib import Path

import pytest
import yaml
from pydantic import ValidationError

from benchsuite.budget import Budget
from benchsuite.errors import BadInput
from benchsuite.files import write_json
from benchsuite.records import (
    KEYS_WHERE_SET,
    SUMMARY_FIGURES,
    SUMMARY_LABELS_BEFORE,
    CurvePoint,
    RunSpec,
    RunSummary,
    read_summary,
    write_curve,
    write_summary,
)

BASELINES = Path(__file__).resolve().parents[1] / "baselines"
SUMMARIES = sorted(BASELINES.glob("*/*/summary.json"))


def test_every_committed_summary_loads_and_todays_round_trip_exactly(tmp_path):
    """Every committed summary.json reads (the labels of files before the glossary as
    `algorithm`, `algo` and `human`), and one in today's schema writes back what it read."""
    assert len(SUMMARIES) > 100
    current = 0
    for file in SUMMARIES:
        summary = read_summary(file.parent)
        assert summary.status == "done" and summary.final_success is not None
        written = json.loads(file.read_text())
        renamed = {SUMMARY_LABELS_BEFORE.get(key, key): value for key, value in written.items()}
        if list(renamed) == list(summary.to_file()):  # today's schema, labels aside
            write_summary(tmp_path, summary)
            again = json.loads((tmp_path / "summary.json").read_text())
            assert list(again.items()) == list(renamed.items()), file
            current += 1
    assert current > 100


SPECS = sorted(BASELINES.glob("**/spec.yaml"))


def test_every_committed_spec_reads_as_the_run_it_names():
    """Every committed spec.yaml (labels written as `algorithm_name`, `human_name` before
    the glossary) reads as a RunSpec whose id is its own and its folder's."""
    assert len(SPECS) > 300
    for path in SPECS:
        record = yaml.safe_load(path.read_text())
        spec = RunSpec.from_record(record)
        assert spec.run_id == record["run_id"] == path.parent.name, path
        assert isinstance(spec.budget, Budget)


def test_a_spec_is_written_with_its_labels_and_reads_back_equal():
    budget = Budget(env_steps=100, eval_every=50, horizon=20)
    spec = RunSpec("t", "reach-v3", "pvp", {"algo": "pvp"}, "careful", {"epsilon": 0.1}, 3, budget)
    record = spec.as_record()
    assert record["algorithm_label"] == "pvp" and record["human_label"] == "careful"
    assert "algorithm_name" not in record
    assert RunSpec.from_record(yaml.safe_load(yaml.safe_dump(record))) == spec


def test_an_old_summary_loads_migrated():
    """Before total_human_steps (and the discounted figures, time_s) existed."""
    folder = BASELINES / "task-pilot" / "door-open-v3.bc.imperfect.s100-e0117e8a25"
    old = json.loads((folder / "summary.json").read_text())
    assert "total_human_steps" not in old and "time_s" not in old
    summary = read_summary(folder)
    assert summary.human_steps == old["human_steps"] - old["dataset_human_steps"]
    assert summary.total_human_steps == old["human_steps"]
    assert summary.time_s is None and summary.bound_discounted is None
    assert summary.final_success == old["final_success"]


def test_a_summary_file_has_the_fields_in_order_with_nulls_and_some_keys_only_where_set(
    tmp_path,
):
    budget = Budget(env_steps=100, eval_every=50)
    spec = RunSpec("t", "reach-v3", "pvp", {"algo": "pvp"}, "careful", {}, 0, budget)
    failed = RunSummary.of_spec(spec, "failed", wall_s=1.5, error="ValueError: no")
    data = failed.to_file()
    labels = ["run_id", "suite", "algorithm_label", "algorithm_name", "task", "human_label"]
    assert list(data)[:6] == labels and (data["algorithm_label"], data["human_label"]) == (
        "pvp",
        "careful",
    )
    always = [key for key in SUMMARY_FIGURES if key not in KEYS_WHERE_SET]
    assert list(data)[8:-1] == always and list(data)[-1] == "error"
    assert data["final_success"] is None and data["wall_s"] == 1.5
    assert "error" not in RunSummary.of_spec(spec, "done").to_file()
    measured = RunSummary.of_spec(spec, "done", train_success=0.5, dependence=0.25).to_file()
    assert measured["train_success"] == 0.5 and measured["dependence"] == 0.25
    write_summary(tmp_path, failed)
    assert read_summary(tmp_path) == failed
    with pytest.raises(ValidationError):  # frozen
        failed.status = "done"


def test_a_malformed_summary_is_bad_input_naming_its_file(tmp_path):
    write_json(tmp_path / "summary.json", {"run_id": "x", "status": "done"})
    with pytest.raises(BadInput, match=r"summary\.json"):
        read_summary(tmp_path)
    assert read_summary(tmp_path / "none") is None


def test_a_curve_point_is_a_row_of_curve_csv_in_the_file_order(tmp_path):
    plain = CurvePoint(
        env_steps=0,
        success=0.5,
        mean_return=4.25,
        human_steps=None,
        intervention_rate=None,
        train_s=0.1,
    )
    assert list(plain.row()) == [
        "env_steps",
        "success",
        "return",
        "human_steps",
        "intervention_rate",
        "train_success",
        "train_s",
    ]
    costly = plain.model_copy(update={"cost": 2.0, "extras": {"ratio": 4.0}})
    assert list(costly.row())[-2:] == ["cost", "ratio"]
    write_curve(tmp_path, [plain, costly])
    assert (tmp_path / "curve.csv").read_text().splitlines() == [
        "env_steps,success,return,human_steps,intervention_rate,train_success,train_s,cost,ratio",
        "0,0.5,4.25,,,,0.1,,",
        "0,0.5,4.25,,,,0.1,2.0,4.0",
    ]
