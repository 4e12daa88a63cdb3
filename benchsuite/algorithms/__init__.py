"""Built-in algorithm plugins register here (`ALGORITHMS.register`)."""
