"""The torch-free layers stay torch-free: the training config (with its
validation), the model specs and their factory, the normalization statistics,
the episode sets and the held-out suite, the evaluation loop, the process
rules, the runtime (Navigator, the ONNX policy). A subprocess
imports each, so no earlier import hides one."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

TORCH_FREE = [
    "curinav_ros.core",
    "curinav_ros.processes",
    "curinav_ros.model.config",
    "curinav_ros.model.specs",
    "curinav_ros.model.normalization",
    "curinav_ros.learning.eval.episodes",
    "curinav_ros.learning.eval.heldout",
    "curinav_ros.learning.eval.evaluation",
    "curinav_ros.runtime",
    "curinav_ros.runtime.onnx_policy",
]


@pytest.mark.parametrize("module", TORCH_FREE)
def test_module_imports_without_torch(module: str) -> None:
    code = (
        f"import sys, {module}\n"
        "heavy = sorted(m for m in ('torch', 'rclpy', 'matplotlib') if m in sys.modules)\n"
        "assert not heavy, heavy\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr


def test_config_validation_runs_without_torch() -> None:
    code = (
        "import sys\n"
        "from curinav_ros.model.config import TrainConfig\n"
        "from curinav_ros.model.specs import model_specs\n"
        "from curinav_ros.resources import config_dir\n"
        "cfg = TrainConfig.from_yaml(config_dir() / 'train' / 'icm_entropy_paper_zscore.yaml')\n"
        "ac, icm = model_specs(cfg)\n"
        "assert ac.input_normalization == 'zscore' and len(ac.input_mean) == ac.num_beams + 3\n"
        "assert icm is not None and len(icm.laser_mean) == ac.num_beams\n"
        "assert 'torch' not in sys.modules\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr


@pytest.mark.parametrize("name", ["icm_entropy", "icm_entropy_paper_zscore", "a3c_minus_nolstm"])
def test_one_model_factory_for_trainer_checkpoint_and_loader(name: str, tmp_path) -> None:
    from curinav_ros.learning.train.shared import build_shared
    from curinav_ros.model.checkpoint import load_checkpoint, save_checkpoint
    from curinav_ros.model.config import TrainConfig
    from curinav_ros.model.specs import model_specs
    from curinav_ros.resources import config_dir

    config = TrainConfig.from_yaml(config_dir() / "train" / f"{name}.yaml")
    ac_spec, icm_spec = model_specs(config)
    shared = build_shared(config)
    assert shared.actor_critic.spec == ac_spec
    assert (shared.icm.spec if shared.icm is not None else None) == icm_spec
    path = tmp_path / "c.pt"
    save_checkpoint(path, actor_critic=shared.actor_critic, icm=shared.icm, config=config, counters={})
    data = load_checkpoint(path)
    assert (data["network_spec"], data["icm_spec"]) == (ac_spec, icm_spec)


# The package's layers, from the bottom up: a module may import its own layer and
# the layers below it, never one above (lazy imports inside functions included).
LAYERS = [
    ("curinav_ros.processes", "curinav_ros.resources", "curinav_ros._moved"),
    ("curinav_ros.core",),
    ("curinav_ros.model", "curinav_ros.viz", "curinav_ros.envs"),
    ("curinav_ros.runtime",),
    ("curinav_ros.learning",),
    ("curinav_ros.ros",),
    ("curinav_ros.bench",),
    ("curinav_ros.cli",),
]
PACKAGE = Path(__file__).resolve().parents[1] / "curinav_ros"


def _layer(module: str) -> int | None:
    for i, names in enumerate(LAYERS):
        if any(module == n or module.startswith(n + ".") for n in names):
            return i
    return None


def _module_imports() -> dict[str, set[str]]:
    """Each module of the package -> the package's modules it imports (every
    ``import`` statement in the file, at any depth)."""
    files = {
        ".".join(("curinav_ros", *p.relative_to(PACKAGE).with_suffix("").parts)).removesuffix(".__init__"): p
        for p in PACKAGE.rglob("*.py")
    }
    graph: dict[str, set[str]] = {}
    for module, path in files.items():
        package = module if path.name == "__init__.py" else module.rpartition(".")[0]
        targets: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets.update(a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:  # relative: from the module's package, `level` - 1 up
                    parts = package.split(".")
                    base = ".".join(parts[: len(parts) - node.level + 1] + ([base] if base else []))
                for a in node.names:  # `from pkg import module` names a module
                    targets.add(f"{base}.{a.name}" if f"{base}.{a.name}" in files else base)
        graph[module] = {t for t in targets if t in files and t != module}
    return graph


def test_no_module_imports_a_layer_above_its_own() -> None:
    graph = _module_imports()
    # the parser sees imports, both at the top and inside functions
    assert "curinav_ros.model.checkpoint" in graph["curinav_ros.runtime.torch_policy"]
    assert "curinav_ros.runtime.torch_policy" in graph["curinav_ros.runtime.models"]
    unplaced = sorted(m for m in graph if m != "curinav_ros" and _layer(m) is None)
    assert not unplaced, f"modules in no layer: {unplaced}"
    upward = sorted(
        f"{m} -> {t}" for m, ts in graph.items() if m != "curinav_ros" for t in ts if _layer(t) > _layer(m)
    )
    assert not upward, "imports running back up a layer:\n" + "\n".join(upward)


def test_no_circle_of_imports() -> None:
    graph = _module_imports()
    done: set[str] = set()

    def visit(module: str, path: list[str]) -> None:
        if module in path:
            raise AssertionError("import circle: " + " -> ".join(path[path.index(module):] + [module]))
        if module in done:
            return
        for target in sorted(graph[module]):
            visit(target, path + [module])
        done.add(module)

    for module in sorted(graph):
        visit(module, [])
