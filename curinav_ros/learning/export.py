"""``curinav export MODEL --onnx``: a checkpoint's actor-critic as an ONNX graph.

One decision step with the recurrent state explicit: inputs ``obs`` (B, beams +
visit values + 3; ``core/observation.py``) and, for an LSTM policy, ``h`` and ``c``
(B, cells); outputs ``logits`` (B, 3), ``value`` (B,) and ``h_out``, ``c_out``. The
batch axis is dynamic. The input normalization (z-scores, laser gain) is inside the
graph. The observation contract the runtime needs (``runtime/onnx_policy.py`` reads
and checks it) is in the model's metadata: the checkpoint's whole simulator config
(beams, field of view, maximum range, goal encoding, step sizes, goal radius) as
JSON, the observation size, the actions and the recurrent cells, plus where it came
from (variant, training maps, counters) for the reports of ``curinav evaluate``.
"""

from __future__ import annotations

import io
import json
import warnings
from pathlib import Path

import torch
from torch import nn

from curinav_ros.core.files import atomic_write_bytes
from curinav_ros.core.observation import observation_size
from curinav_ros.model.checkpoint import build_models, load_checkpoint
from curinav_ros.model.networks import ActorCritic
from curinav_ros.runtime.onnx_policy import FORMAT, VERSION, contract_metadata

OPSET = 17


class _Step(nn.Module):
    """ActorCritic.forward with the LSTM state as separate tensors (ONNX has no tuples)."""

    def __init__(self, model: ActorCritic) -> None:
        super().__init__()
        self.model = model

    def forward(self, obs: torch.Tensor, h: torch.Tensor, c: torch.Tensor) -> tuple[torch.Tensor, ...]:
        logits, value, new = self.model(obs, (h, c))
        return logits, value, new[0], new[1]


class _StepFeedForward(nn.Module):
    """ActorCritic.forward of a policy without an LSTM."""

    def __init__(self, model: ActorCritic) -> None:
        super().__init__()
        self.model = model

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        logits, value, _ = self.model(obs, None)
        return logits, value


def export_onnx(checkpoint: str | Path, out: str | Path) -> Path:
    """Write the ONNX export of ``checkpoint`` to ``out`` (atomically); CheckpointError for a
    checkpoint that cannot be used."""
    import onnx  # the exporter's dependency (the test extra); the runtime needs onnxruntime only

    from curinav_ros.learning.eval.report import training_maps

    data = load_checkpoint(checkpoint)
    model, _ = build_models(data)
    model.eval()
    spec = model.spec
    config = data["train_config_obj"]
    obs = torch.zeros(2, observation_size(spec.num_beams, spec.visit_features))
    names_in, names_out = ["obs"], ["logits", "value"]
    args: tuple[torch.Tensor, ...] = (obs,)
    if spec.use_lstm:
        args += (torch.zeros(2, spec.lstm_cells), torch.zeros(2, spec.lstm_cells))
        names_in += ["h", "c"]
        names_out += ["h_out", "c_out"]
    axes = {name: {0: "batch"} for name in names_in + names_out}
    step = _Step(model) if spec.use_lstm else _StepFeedForward(model)
    buf = io.BytesIO()
    # The TorchScript exporter (dynamo=False; deprecated upstream, present in the pinned torch):
    # the torch.export one took over twice the CPU time for this small graph.
    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        torch.onnx.export(
            step, args, buf, input_names=names_in, output_names=names_out, dynamic_axes=axes,
            opset_version=OPSET, dynamo=False,
        )  # fmt: skip
    graph = onnx.load_from_string(buf.getvalue())
    counters = data["counters"] if isinstance(data.get("counters"), dict) else {}
    meta = {
        "curinav_format": FORMAT,
        "curinav_version": str(VERSION),
        **contract_metadata(config.sim, spec.num_actions, spec.lstm_cells if spec.use_lstm else 0),
        "variant": config.variant,
        "train_map": training_maps(config, str(data.get("map", config.run.map))),
        "env_steps": str(int(counters.get("env_steps", 0))),
        "updates": str(int(counters.get("updates", 0))),
        "exported_from": Path(checkpoint).name,
    }
    for key, value in meta.items():
        entry = graph.metadata_props.add()
        entry.key, entry.value = key, value
    graph.producer_name = "curinav_ros"
    graph.doc_string = "curinav_ros actor-critic, one step: " + json.dumps(
        {"inputs": names_in, "outputs": names_out}
    )
    onnx.checker.check_model(graph)
    text = graph.SerializeToString()
    out = Path(out)
    atomic_write_bytes(out, lambda f: f.write(text))
    return out
