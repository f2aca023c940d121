"""Time to load a CASPR robot and a CASPR trajectory (cdpr_monitor.caspr; target: a robot within 0.5 s).

    .venv/bin/cdpr-python scripts/bench_caspr.py [--repeat 20]

For every model folder in params/caspr/models: the first load in this process (cold: the first
call also imports nothing more, the module is imported before timing), then the best and the
median of ``--repeat`` loads of the robot (bodies + cables XML, the default cable set: safe XML
read, validation, the reference-point choice) and of each of its quintic_spline_trajectory
entries.  Also the cost of a Model built from the loaded robot (Model.from_params).
"""

from __future__ import annotations

import argparse
import statistics
import time
import xml.etree.ElementTree as ET
from pathlib import Path

from cdpr_monitor import caspr
from cdpr_monitor.model import Model

MODELS = Path(__file__).resolve().parents[1] / "params" / "caspr" / "models"


def _times(fn: object, repeat: int) -> tuple[float, float, float]:
    out = []
    for _ in range(repeat + 1):
        t0 = time.perf_counter()
        fn()  # type: ignore[operator]
        out.append(time.perf_counter() - t0)
    return out[0], min(out[1:]), statistics.median(out[1:])


def main() -> None:
    """Print the load times (ms) of every shipped CASPR robot and trajectory."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=20, help="loads timed after the first one")
    args = ap.parse_args()
    print(f"{'what':<52} {'first ms':>9} {'best ms':>9} {'median ms':>9}")
    worst = 0.0
    for folder in sorted(p for p in MODELS.iterdir() if p.is_dir()):
        first, best, med = _times(lambda f=folder: caspr.load_caspr_model(f), args.repeat)
        worst = max(worst, first, med)
        print(f"{'robot ' + folder.name:<52} {first * 1e3:9.2f} {best * 1e3:9.2f} {med * 1e3:9.2f}")
        robot = caspr.load_caspr_model(folder)
        first, best, med = _times(lambda r=robot: Model.from_params(r), args.repeat)
        print(f"{'  Model.from_params':<52} {first * 1e3:9.2f} {best * 1e3:9.2f} {med * 1e3:9.2f}")
        trajectories = caspr.caspr_model_files(folder)[2]
        for e in ET.parse(trajectories).getroot().iter("quintic_spline_trajectory"):
            tid = e.get("id", "")
            first, best, med = _times(lambda t=tid, f=trajectories: caspr.load_caspr_trajectory(f, t), args.repeat)
            print(f"{'  trajectory ' + tid:<52} {first * 1e3:9.2f} {best * 1e3:9.2f} {med * 1e3:9.2f}")
    print(f"slowest robot load (first or median): {worst * 1e3:.2f} ms (target 500 ms)")


if __name__ == "__main__":
    main()
