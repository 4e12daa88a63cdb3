"""Datasets of human interventions in Minari's format: recorded by `benchsuite collect` (or by
a suite's `datasets:` section), replayed by the `dataset` human, measured by `dataset inspect`.

    record.py   EpisodeRecorder: the Gymnasium wrapper that keeps every step of a run
    store.py    where datasets live, writing them with Minari, reading and checking them
    collect.py  one collection run (an algorithm with a simulated human) into a dataset
    quality.py  the data-quality figures of a dataset
    judge.py    the person in a dataset, measured; a simulated human fitted to it
"""
