"""Optuna studies of an algorithm's config (the human:agent ratio first): study files
(config), the search space (space), a trial's runs through the suite runner (trials), the
storage and worker processes (driver), and the tables and plots (output)."""

import optuna

optuna.logging.set_verbosity(optuna.logging.WARNING)  # the commands print what matters
