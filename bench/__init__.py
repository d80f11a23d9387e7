"""`make bench`: the toolkit timed against a plain SciPy baseline, in one process."""
