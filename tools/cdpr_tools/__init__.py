"""Development tools of cdpr_monitor, outside the installed runtime package: the speed benchmarks
(:mod:`cdpr_tools.benchmarks`, ``scripts/bench.sh``), the soundness sweep against a float
reference (:mod:`cdpr_tools.sweep`, ``scripts/sweep.sh``) and the measured-inputs table of
docs/soundness.md (:mod:`cdpr_tools.measured_table`).

They use the library (``cdpr_monitor``) and, for the node benchmarks, its nodes; the runtime
package imports nothing from here.  ``scripts/setup.sh`` installs this tree into ``.venv`` in
editable mode (``pip install --no-deps --no-build-isolation -e tools``).
"""
