"""Speed measurements of the simulator (and, later, trainer and policy)."""
