"""Verdicts that keep their error rate: the exact paired sign-flip test (`signflip`), the
error spent over comparisons and looks at the data (`error`), and the seeds a verdict needs
(`power`). Pure functions on arrays; the report and the suite checks build on them."""
