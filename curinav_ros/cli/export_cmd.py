"""`curinav export MODEL -o FILE.onnx`: a checkpoint as an ONNX model for the torch-free runtime;
`-o FILE.pt`: its policy's weights alone, as the bundled and published models hold them."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "export",
        help="export a checkpoint's policy to ONNX (runs with onnxruntime, without torch) or as its weights",
        description="-o FILE.onnx writes the actor-critic of MODEL as one decision step in ONNX: inputs "
        "obs and the LSTM state h, c; outputs logits, value and the new state. Its metadata carries the "
        "observation contract (beams, field of view, maximum range, goal encoding, step sizes: the "
        "checkpoint's simulator config). policy_node model:=FILE, Navigator.load(FILE) and "
        "`curinav evaluate --model FILE` run it with onnxruntime alone (the [onnx] extra). "
        "-o FILE.pt writes the policy's weights with the config and counters, without the ICM and "
        "the optimizer statistics (a run's best.pt as the published models hold it).",
    )
    p.add_argument("model", type=Path, help="checkpoint (.pt) written by `curinav train`, or a bundled one")
    p.add_argument("--onnx", action="store_true", help="export to ONNX (also implied by -o FILE.onnx)")
    p.add_argument("-o", "--output", type=Path, required=True,
                   help="the file to write: FILE.onnx (ONNX) or FILE.pt (the policy's weights alone)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    suffix = args.output.suffix.lower()
    if args.onnx and suffix != ".onnx":
        raise ValueError(f"-o {args.output}: an ONNX model's name ends in .onnx (the runtime goes by it)")
    if suffix == ".pt":
        return export_weights(args.model, args.output)
    if suffix != ".onnx":
        raise ValueError(f"-o {args.output}: FILE.onnx (an ONNX model) or FILE.pt (the policy's weights)")
    try:
        import onnx  # noqa: F401
    except ImportError:
        raise ValueError("export needs the onnx package: pip install onnx (the [export] extra)") from None
    from curinav_ros.learning.export import export_onnx
    from curinav_ros.runtime.onnx_policy import OnnxPolicy

    path = export_onnx(args.model, args.output)
    policy = OnnxPolicy.load(path)  # what the runtime will read, checked now
    laser, enc = policy.sim_config.laser, policy.sim_config.observation
    print(
        f"wrote {path} ({path.stat().st_size / 1024:.0f} KiB): {laser.num_beams} beams over "
        f"{laser.fov_deg:g} deg, max range {laser.max_range:g} m, goal encoding {enc.goal_encoding}, "
        f"LSTM {policy.lstm_cells or 'none'}"
    )
    return 0


def export_weights(model: Path, output: Path) -> int:
    from curinav_ros.model.checkpoint import save_policy_weights

    if output.resolve() == model.resolve():
        raise ValueError(f"-o {output}: that is MODEL itself; write the weights to another file")
    data = save_policy_weights(model, output)
    steps = int(data["counters"].get("env_steps", 0))
    print(f"wrote {output} ({output.stat().st_size / 1024:.0f} KiB): the policy of {model}, "
          f"{steps:,} env steps, without ICM and optimizer state")
    return 0
