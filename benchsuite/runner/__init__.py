"""Suite -> RunSpecs (plan) -> results on disk (execute, store)."""
