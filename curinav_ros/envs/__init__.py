"""Framework adapters over the simulator core (gymnasium)."""
