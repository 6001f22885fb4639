"""The shared Adam really shares its statistics (and the weights) across processes."""

import torch
import torch.multiprocessing as mp

from curinav_ros.learning.train.shared import SharedAdam


def _child_step(model: torch.nn.Linear, optim: SharedAdam) -> None:
    model.weight.grad = torch.ones_like(model.weight)
    model.bias.grad = torch.ones_like(model.bias)
    optim.step()


def test_two_processes_update_one_set_of_moments():
    torch.manual_seed(0)
    model = torch.nn.Linear(3, 2)
    model.share_memory()
    optim = SharedAdam(model.parameters(), lr=0.1, betas=(0.9, 0.999), eps=1e-8)
    before = model.weight.detach().clone()
    ctx = mp.get_context("spawn")
    for _ in range(2):  # two separate processes, one after the other
        p = ctx.Process(target=_child_step, args=(model, optim))
        p.start()
        p.join(timeout=60)
        assert p.exitcode == 0
    state = optim.state[model.weight]
    # Both children's steps landed in the parent's shared state.
    assert state["step"].item() == 2
    # exp_avg after two gradients of 1: 0.1 then 0.1*0.9 + 0.1 = 0.19
    torch.testing.assert_close(state["exp_avg"], torch.full_like(model.weight, 0.19))
    torch.testing.assert_close(state["exp_avg_sq"], torch.full_like(model.weight, 0.001 * 0.999 + 0.001))
    # And the weights moved by two Adam steps of lr 0.1 (bias-corrected step = lr each time).
    torch.testing.assert_close(model.weight.detach(), before - 0.2, atol=1e-5, rtol=0)
