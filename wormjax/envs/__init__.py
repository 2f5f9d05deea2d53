"""Simulated environments (MuJoCo / MJX)."""
