"""Analyses that make circuits interpretable: operator correlations (Fig. 2A-J), fixed points and
bifurcations (Fig. 2K-M), and sensory-to-motor pathways."""
