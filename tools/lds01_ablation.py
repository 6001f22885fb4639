"""Which part of the LDS-01 preset costs a model its success: evaluate a checkpoint with the
preset taken apart, one property of the real scanner at a time.

    .venv/bin/python tools/lds01_ablation.py MODEL.pt [--maps map3 map4]

Prints success % per map for the nominal 72-beam laser, the full ``lds01`` preset and
each part of it alone (the other properties nominal):
- geometry: 360 readings at 1 deg, min-pooled to the model's beams by the scan adapter;
- 3.5 m range: the LDS-01's range_max (nominal: the model's 7 m);
- noise and drops: its range noise (10 mm, 3.5 %) and 1 % lost readings;
- geometry with noise and drops, at 7 m.
The same fixed episode sets and 400-step cap as `curinav evaluate --max-steps 400`.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

from curinav_ros.core.config import SENSOR_PRESETS, LaserConfig, RandomizationConfig, ScannerConfig
from curinav_ros.learning.eval import report

NOMINAL_RANGE = (LaserConfig().max_range,) * 2  # m: the model's own beams
NO_NOISE = {"range_noise": (0.0, 0.0), "range_noise_rel": (0.0, 0.0), "drop_rate": (0.0, 0.0)}


def variants() -> dict[str, RandomizationConfig | None]:
    lds = SENSOR_PRESETS["lds01"]
    native = ScannerConfig()  # the model's 72 beams, cast directly
    return {
        "nominal": None,
        "lds01": lds,
        "geometry only": replace(lds, laser_max_range=NOMINAL_RANGE, **NO_NOISE),
        "3.5 m range only": replace(lds, scanner=native, **NO_NOISE),
        "noise and drops only": replace(lds, scanner=native, laser_max_range=NOMINAL_RANGE),
        "geometry, noise, drops (7 m)": replace(lds, laser_max_range=NOMINAL_RANGE),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("model")
    ap.add_argument("--maps", nargs="+", default=["map3", "map4"])
    args = ap.parse_args()
    print("| variant | " + " | ".join(args.maps) + " |")
    print("|---|" + "---:|" * len(args.maps))
    for name, randomization in variants().items():
        sensor = None if randomization is None else f"ablation:{name}"
        rep = report.evaluate_checkpoint(
            args.model, args.maps, max_steps=400, sensor=sensor, sensor_config=randomization
        )
        cells = " | ".join(f"{r['success_pct']:.1f}" for r in rep.rows)
        print(f"| {name} | {cells} |", flush=True)


if __name__ == "__main__":
    main()
