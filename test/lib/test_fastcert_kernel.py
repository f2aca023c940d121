"""The layout of the compiled kernel (cdpr_monitor.fastcert): one kernel for every system
size (12 unknowns for 6 cables, 12 + n with the lambda unknowns for fewer), the model passed
as one named tuple, and the NEAR_TAUT status decided in one place, by the rule of
``verdict.near_taut_margins`` (the reference's)."""

from __future__ import annotations

import numpy as np

from cdpr_monitor import fastcert, runner
from cdpr_monitor.params import load_case
from cdpr_monitor.verdict import near_taut_margins


def test_one_kernel_for_every_system_size() -> None:
    """No second copy of the kernel, the Krawczyk test or the front end for fewer cables."""
    names = set(vars(fastcert))
    assert "_kernel" in names and "_krawczyk" in names and "certify_configuration_fast" in names
    copies = sorted(n for n in names if n.endswith("_combined") or n in ("_newton_chord", "_certify_combined"))
    assert copies == ["_first_radius_combined"], copies  # the one size-specific rule of the first box
    assert [fastcert._system_size(n) for n in range(1, 7)] == [13, 14, 15, 16, 17, 12]


def test_the_model_reaches_the_kernel_as_one_named_tuple() -> None:
    model = runner.build(load_case()).model
    mdl = fastcert._unpack_model(fastcert.pack_model(model), model.n_cables)
    assert isinstance(mdl, fastcert.KernelModel)
    assert mdl._fields == ("aff_lo", "aff_hi", "aff_mid", "exit_pts", "d2_lo", "d2_hi", "d2_mid",
                           "com_lo", "com_hi", "wt_lo", "wt_hi", "aff_m", "aff_r")
    assert np.array_equal(mdl.aff_lo, model.affine.lo) and np.array_equal(mdl.exit_pts, model.exit_points)


def test_the_kernels_near_taut_is_the_verdicts_rule() -> None:
    """fastcert._near_taut (compiled, every system size) and verdict.near_taut_margins (the
    reference's) agree on random margins, NaN bounds, empty and full straddling sets."""
    rng = np.random.default_rng(22)
    m = 8
    checked = {True: 0, False: 0}
    for trial in range(4000):
        lo = rng.uniform(-2e-3, 1e-3, m)
        hi = lo + rng.uniform(0.0, 2e-3, m)
        if trial % 7 == 0:
            lo[rng.integers(m)] = np.nan
        if trial % 11 == 0:
            hi[rng.integers(m)] = np.nan
        n = int(rng.integers(1, 7))
        taut = np.sort(rng.choice(m, n, replace=False)).astype(np.int64)
        slack = np.array([c for c in range(m) if c not in taut], dtype=np.int64)
        flags = np.zeros(m, dtype=np.int64)
        for c in slack:
            flags[c] = rng.choice([0, 1, 2], p=[0.4, 0.1, 0.5])
        delta = float(rng.choice([0.0, 1e-4, 1e-3, 3e-3]))
        straddling = [int(c) for c in slack if flags[c] == 2]
        got = bool(fastcert._near_taut(slack, flags, lo, hi, delta))
        assert got == near_taut_margins(lo, hi, straddling, delta), (trial, lo, hi, flags, delta)
        checked[got] += 1
    assert min(checked.values()) > 100, checked
