"""Adam whose statistics live in shared memory, so all A3C workers update one
set of moments (SPEC.md: A3C; as in the compact PyTorch A3C implementations)."""

from __future__ import annotations

from collections.abc import Iterable

import torch


class SharedAdam(torch.optim.Adam):
    def __init__(
        self,
        params: Iterable[torch.nn.Parameter],
        lr: float,
        betas: tuple[float, float],
        eps: float,
    ) -> None:
        super().__init__(params, lr=lr, betas=betas, eps=eps)
        # Create the state eagerly (torch creates it lazily on the first step,
        # which would be per process) and move it to shared memory.
        for group in self.param_groups:
            for p in group["params"]:
                state = self.state[p]
                state["step"] = torch.zeros(())
                state["exp_avg"] = torch.zeros_like(p, memory_format=torch.preserve_format)
                state["exp_avg_sq"] = torch.zeros_like(p, memory_format=torch.preserve_format)
                state["step"].share_memory_()
                state["exp_avg"].share_memory_()
                state["exp_avg_sq"].share_memory_()

    def load_shared_state(self, state_dict: dict) -> None:
        """Load saved statistics in place, keeping them in shared memory."""
        saved = state_dict["state"]
        params = [p for g in self.param_groups for p in g["params"]]
        for index, p in enumerate(params):
            if index not in saved:
                continue
            for key in ("step", "exp_avg", "exp_avg_sq"):
                self.state[p][key].copy_(saved[index][key])
