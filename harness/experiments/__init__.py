"""The thesis's three Ch. 6 experiments run against a live system: the runs, the comparison table, the pictures."""
