"""The MJX rover: a Pioneer 3-AT in a parking street, the paper's three-circuit parking controller,
its kinematic surrogate and Brax adapters (paper Sec. VII)."""
