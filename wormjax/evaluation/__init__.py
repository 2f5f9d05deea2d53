"""Evaluations of the paper: Table I, the noise experiments, and the report that collects them."""
