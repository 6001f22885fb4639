"""An exponential moving average of a model's weights (Polyak averaging), for
evaluation and best.pt only: training always uses the live shared weights.

With a learning rate tuned for fast progress, the greedy policy of the live
weights swings by several points from one evaluation to the next; the average
over the last few hundred updates is a steadier policy to evaluate and keep.
The half-life is counted in updates (not seconds), so the average means the
same on a fast and a slow machine.
"""

from __future__ import annotations

import torch


class WeightAverage:
    def __init__(self, model: torch.nn.Module, halflife_updates: float) -> None:
        """``model`` holds the average (a private copy, never trained)."""
        if halflife_updates <= 0:
            raise ValueError(f"halflife_updates must be > 0, got {halflife_updates!r}")
        self.model = model
        self.halflife = float(halflife_updates)
        self.updates: float | None = None  # update count of the last sample

    @torch.no_grad()
    def sample(self, live: torch.nn.Module, updates: float) -> None:
        """Move the average towards ``live`` by the weight that ``updates - the
        last sample's updates`` new updates deserve (the first sample copies)."""
        if self.updates is None:
            self.model.load_state_dict(live.state_dict())
        else:
            done = max(0.0, updates - self.updates)
            weight = 1.0 - 0.5 ** (done / self.halflife)
            for avg, cur in zip(self.model.state_dict().values(), live.state_dict().values(), strict=True):
                if avg.is_floating_point():
                    avg.lerp_(cur, weight)
                else:
                    avg.copy_(cur)
        self.updates = float(updates)
