#!/usr/bin/env python3
"""Where the compiled certification kernel spends its time: the CPU per call up to each step.

    source .venv/bin/cdpr-env && python scripts/bench_kernel.py record calls.pkl --duration 2
    source .venv/bin/cdpr-env && taskset -c 0 python scripts/kernel_stages.py calls.pkl [--repeat 3]

Builds an instrumented copy of ``cdpr_monitor/fastcert.py`` in a temporary directory (the
installed module is not touched): ``_kernel`` and ``_certify`` take one more argument, ``stop``,
and return right after step ``stop`` of the certificate (1 Newton's method at the mid time, 2 the
residual enclosure, the float Jacobian and the preconditioner Y, 3 the moving centre's residual (mean value form in time), 4
Krawczyk's test and contraction, 5 the slack margins, 0 everything: the statics and tensions
too).  Then it replays a recording of :mod:`bench_kernel` (``record``) through the copy for each
``stop`` and prints, per run of the recording, the best CPU time per call over ``--repeat``
passes (``time.process_time``, us) up to each step, and the step's own share.  A call that fails
early (Newton's method or the preconditioner) returns before the later steps whatever ``stop``
is.  Figures, not a test; the copy compiles the whole kernel once (about 90 s on a quiet core,
cached in the temporary directory only).
"""

from __future__ import annotations

import argparse
import importlib.util
import pickle
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from cdpr_monitor import fastcert, runner
from cdpr_monitor.params import load_case

PARAMS = Path(__file__).resolve().parent.parent / "params"
CASES = {"paper_circle": "paper_case.yaml", "paper_circle_high_gain": "case_paper_high_gain.yaml",
         "ring12": "case_ring12.yaml"}
STEPS = ("Newton", "residual, Y", "moving centre, mean value in time", "Krawczyk", "slack margins", "statics, tensions")

#: the text after which step k returns (each must occur once in fastcert.py)
_AFTER = (
    "        codes[C_FAILURE] = _NEWTON_FAILED\n        return codes, out\n    # Krawczyk\n",
    "    ynext[:, :] = y\n    codes[C_Y_WRITTEN] = 1\n",
    "                         jlo, jhi, dlo, dhi)\n",
    "    box_lo[:] = xlo\n    box_hi[:] = xhi\n",
    "            rmlo, rmhi, vmlo, vmhi, resmlo, resmhi, s_lo, s_hi, mar_lo, mar_hi, flags,\n        )\n",
)
_SIGNATURES = (
    ("yprev, have_y, ynext, near_taut):", "yprev, have_y, ynext, near_taut, stop):"),
    ("yprev, have_y, ynext, near_taut, 12)", "yprev, have_y, ynext, near_taut, 12, stop)"),
    ("ynext, near_taut, 12 + taut.size\n", "ynext, near_taut, 12 + taut.size, stop\n"),
    ("yprev, have_y, ynext, near_taut, nz):", "yprev, have_y, ynext, near_taut, nz, stop):"),
)


def instrumented(source: str) -> str:
    """fastcert's source with the ``stop`` argument (the module docstring); raises
    ``SystemExit`` naming the anchor that fastcert.py no longer has."""
    s = source.replace("from .", "from cdpr_monitor.")
    for old, new in _SIGNATURES:
        if old not in s:
            raise SystemExit(f"kernel_stages: fastcert.py has no {old!r} any more: update _SIGNATURES")
        s = s.replace(old, new)
    for k, anchor in enumerate(_AFTER, start=1):
        if s.count(anchor) != 1:
            raise SystemExit(f"kernel_stages: step {k}'s anchor occurs {s.count(anchor)} times in fastcert.py: "
                             "update _AFTER")
        pad = " " * (8 if k == 3 else 4)  # step 3 returns inside the branch of an interval of time
        s = s.replace(anchor, f"{anchor}{pad}if stop == {k}:\n{pad}    return codes, out\n")
    return s


def load_copy(directory: Path) -> Any:
    """The instrumented module, written to and imported from ``directory``."""
    path = directory / "fastcert_stages.py"
    path.write_text(instrumented(Path(fastcert.__file__).read_text()))
    spec = importlib.util.spec_from_file_location("fastcert_stages", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["fastcert_stages"] = module
    spec.loader.exec_module(module)
    return module


def best_cpu(kernel: Any, pack: np.ndarray, calls: list[tuple[Any, ...]], stop: int, repeat: int) -> float:
    """Best CPU s per call over ``repeat`` passes of the recorded ``calls`` up to ``stop``."""
    best = float("inf")
    for _ in range(repeat):
        args = [(pack, *(a.copy() if isinstance(a, np.ndarray) else a for a in c[1:])) for c in calls]
        c0 = time.process_time()
        for a in args:
            kernel(*a, stop)
        best = min(best, (time.process_time() - c0) / max(1, len(calls)))
    return best


def main() -> int:
    """Print the table (the module docstring)."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("file", help="a recording of scripts/bench_kernel.py record")
    p.add_argument("--repeat", type=int, default=3, help="passes per step, best kept (3)")
    a = p.parse_args()
    with open(a.file, "rb") as f:
        rec = pickle.load(f)
    with tempfile.TemporaryDirectory(prefix="kernel_stages_") as tmp:
        fx = load_copy(Path(tmp))
        packs = {name: fastcert.pack_model(runner.build(load_case(PARAMS / CASES[name])).model) for name in rec}
        t0 = time.perf_counter()
        for name, calls in rec.items():
            fx._kernel(packs[name], *calls[0][1:], 0)
        print(f"instrumented kernel compiled in {time.perf_counter() - t0:.0f} s")
        print("run, calls: CPU us per call up to each step (the step's own in brackets)")
        for name, calls in rec.items():
            cum = [1e6 * best_cpu(fx._kernel, packs[name], calls, stop, a.repeat) for stop in (1, 2, 3, 4, 5, 0)]
            parts = [f"{STEPS[i]} {c:.1f} ({c - (cum[i - 1] if i else 0.0):+.1f})" for i, c in enumerate(cum)]
            print(f"{name} ({len(calls)} calls): " + "; ".join(parts))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
