"""The result types and failure codes (verdict.py), the backend argument, the workspace
``Data(model)`` and the kernel's packed layouts."""

from __future__ import annotations

import dataclasses
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cdpr_monitor import certify, fastcert, runner, verdict
from cdpr_monitor.certify import BackendError, Data, certify_configuration
from cdpr_monitor.linear import SingularSystemError, gauss_elimination
from cdpr_monitor.model import Model
from cdpr_monitor.params import load_case
from cdpr_monitor.tracker import TrackerSettings
from cdpr_monitor.verdict import REASONS, Failure, Status, failure_reason


@pytest.fixture(scope="module")
def setup() -> runner.Setup:
    return runner.build(load_case())


def test_every_failure_has_a_text_and_the_kernel_codes_are_its_values() -> None:
    assert set(REASONS) == set(Failure)
    assert failure_reason(Failure.STATICS_PIVOT, pivot=3) == "statics: pivot 3 holds 0 after preconditioning"
    assert failure_reason(Failure.OVERCONSTRAINED, n=7) == "7 dominant cables: more than 6 is overconstrained"
    assert fastcert._NEWTON_FAILED == Failure.NEWTON_FAILED and fastcert._ST_EMPTY == Failure.STATICS_EMPTY


def test_the_linear_solver_reports_a_code() -> None:
    a = np.array([[1.0, 2.0], [2.0, 4.0]])
    with pytest.raises(SingularSystemError) as err:
        gauss_elimination(a, np.ones(2))
    assert err.value.failure == Failure.STATICS_SINGULAR
    assert str(err.value) == REASONS[Failure.STATICS_SINGULAR]


def test_backend_is_checked_up_front(setup: runner.Setup) -> None:
    with pytest.raises(BackendError, match="unknown certification backend 'numpy'"):
        TrackerSettings(backend="numpy")
    with pytest.raises(BackendError):
        dataclasses.replace(setup.tracker.settings, backend="")
    seg = next(iter(setup.controller.segments(0.001)))
    model = setup.model
    with pytest.raises(BackendError):
        certify_configuration(model, Data(model), (2, 3, 4, 5, 6, 7), seg, 0.0, 1e-4, setup.tracker.guess,
                              backend="fast")


def test_both_backends_give_one_verdict(setup: runner.Setup) -> None:
    model = setup.model
    seg = next(iter(setup.controller.segments(0.001)))
    x0 = setup.tracker.guess
    for taut, s_lo, s_hi in (((2, 3, 4, 5, 6, 7), 0.0, 1e-3), ((0, 2, 3, 4, 5, 6), 0.0, 1e-3),
                             ((2, 3, 4, 5, 6), 0.0, 0.0), ((0, 1, 2, 3, 4, 5, 6), 0.0, 1e-3)):
        vc = certify_configuration(model, Data(model), taut, seg, s_lo, s_hi, x0, backend="compiled")
        vr = certify_configuration(model, Data(model), taut, seg, s_lo, s_hi, x0, backend="reference")
        assert (vc.status, vc.failure, vc.reason) == (vr.status, vr.failure, vr.reason), taut
    assert vc.status == Status.OVERCONSTRAINED and vc.failure == Failure.OVERCONSTRAINED


def test_workspace_is_built_from_its_model(setup: runner.Setup) -> None:
    model = setup.model
    data = Data(model)
    assert data.model is model and data.n_cables == model.n_cables and data.certifications == 0
    assert data.model_pack.shape == (fastcert.model_layout(model.n_cables)[-1],)
    other = Model.from_params(load_case().robot)
    seg = next(iter(setup.controller.segments(0.001)))
    for backend in certify.BACKENDS:
        with pytest.raises(ValueError, match="workspace was built for model"):
            certify_configuration(other, data, (2, 3, 4, 5, 6, 7), seg, 0.0, 1e-4, setup.tracker.guess,
                                  backend=backend)
    assert setup.tracker.data.model is model


def test_model_pack_round_trip(setup: runner.Setup) -> None:
    model = setup.model
    m = model.n_cables
    parts = fastcert._unpack_model(fastcert.pack_model(model), m)
    aff_lo, aff_hi, aff_mid, exit_pts, d2_lo, d2_hi, d2_mid, com_lo, com_hi, wt_lo, wt_hi, aff_m, aff_r = parts
    # the affine coefficients' midpoints and radii, as the kernel's _mid_rad gives them (enclosing)
    ref = [fastcert._mid_rad(lo, hi) for lo, hi in zip(aff_lo.ravel(), aff_hi.ravel(), strict=True)]
    assert np.array_equal(aff_m.ravel(), [r[0] for r in ref]) and np.array_equal(aff_r.ravel(), [r[1] for r in ref])
    assert np.all(aff_m - aff_r <= aff_lo) and np.all(aff_hi <= aff_m + aff_r)
    assert np.array_equal(aff_lo, model.affine.lo) and np.array_equal(aff_hi, model.affine.hi)
    assert np.array_equal(aff_mid, model.affine_mid) and np.array_equal(exit_pts, model.exit_points)
    assert np.array_equal(d2_lo, model.d2.lo) and np.array_equal(d2_hi, model.d2.hi)
    assert np.array_equal(d2_mid, model.d2_mid)
    assert np.array_equal(com_lo, model.com_affine.lo) and np.array_equal(com_hi, model.com_affine.hi)
    assert np.all(wt_lo <= model.weight.hi) and np.all(model.weight.lo <= wt_hi)
    seg = next(iter(setup.controller.segments(0.001)))
    rho0, v0, vc, t_a = fastcert._unpack_segment(seg.packed, m)
    assert np.array_equal(rho0, seg.length) and np.array_equal(v0, seg.velocity)
    assert np.array_equal(vc, seg.commanded) and t_a == seg.time_constant
    assert seg.packed.shape == (fastcert.segment_layout(m)[-1],)
    lay = fastcert.OutLayout(*fastcert.out_layout(17, m))
    assert (lay.box_lo, lay.margins_lo, lay.beta, lay.size) == (17, 51, 51 + 4 * m, 53 + 4 * m)


def test_no_import_cycle() -> None:
    """The compiled kernel does not import the reference (certify imports it)."""
    code = "import sys, cdpr_monitor.fastcert; print('cdpr_monitor.certify' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
    assert verdict.Verdict is certify.Verdict


def test_no_branching_on_reason_text() -> None:
    """The library decides on codes (Failure, Successor, Status), never on a reason's text."""
    pattern = re.compile(r"\bin\s+[\w.\[\]]*\.reason\b|\.reason\s*[=!]=|\.reason\.(startswith|endswith|find|index)\(")
    src = Path(certify.__file__).parent
    offenders = [
        f"{path.relative_to(src)}:{k}: {line.strip()}"
        for path in sorted(src.rglob("*.py"))
        for k, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if pattern.search(line)
    ]
    assert not offenders, offenders


def test_failure_errors_keep_their_code_through_pickle() -> None:
    import pickle

    err = pickle.loads(pickle.dumps(SingularSystemError(Failure.STATICS_NOT_CONTRACTING, beta=1.5)))
    assert isinstance(err, SingularSystemError) and err.failure == Failure.STATICS_NOT_CONTRACTING
    assert str(err) == "||I - Y A||_inf = 1.5 >= 1: not contracting"
    cert = pickle.loads(pickle.dumps(certify.CertificationError(Failure.KRAWCZYK_FAILED)))
    assert cert.failure == Failure.KRAWCZYK_FAILED and str(cert) == REASONS[Failure.KRAWCZYK_FAILED]


def test_package_exports_resolve() -> None:
    """Every name of ``cdpr_monitor.__all__`` is importable from the package (lazily)."""
    import cdpr_monitor

    for name in cdpr_monitor.__all__:
        assert getattr(cdpr_monitor, name) is not None, name
    assert cdpr_monitor.Status is verdict.Status and cdpr_monitor.Verdict is verdict.Verdict
    with pytest.raises(AttributeError, match="no attribute"):
        cdpr_monitor.no_such_name  # noqa: B018
