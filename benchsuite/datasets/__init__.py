"""Datasets of human interventions in Minari's format: recorded by `benchsuite collect` (or by
a suite's `datasets:` section), replayed by the `dataset` human, measured by `dataset inspect`,
rendered by `dataset replay --video` (benchsuite/video.py). The episode recorder is
benchsuite/recording.py; a collection run is benchsuite/runner/collect.py.

    store.py    where datasets live, writing them with Minari, reading and checking them
    recipe.py   a suite's recipe of a dataset (the algorithm and simulated human collecting it)
    human.py    the recorded human: a dataset in the loop, with an optional online human
    quality.py  the data-quality figures of a dataset
    judge.py    the person in a dataset, measured by an intention rule
    fit.py      a simulated human fitted to the person's figures
    fit_check.py  whether a fitted human's replay reproduces them
"""
