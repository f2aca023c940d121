"""bringup: winch_sim, certifier and recorder in one process (the demo).

With ``--output standard`` winch_sim publishes a ros2_control robot's topics (JointState,
velocity commands) and a joint_input node, in the same process, converts them for the
certifier.

Runs the case until every segment is published and certified, then closes the bag and prints
the lag figures and the configuration-change table as received on ``configuration_change``.
Options set the nodes' parameters; ``--ros-args`` (e.g. ``--params-file``) go to all nodes.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence

from rclpy.context import Context
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter

from cdpr_msgs.msg import ConfigurationChange

from ..node_params import WinchSimParams
from ..records import CAUSE_NAMES
from ..report import change_line, configuration_table
from . import common
from .certifier import PARAMETERS as Certifier_PARAMETERS
from .certifier import Certifier
from .joint_input import PARAMETERS as JointInput_PARAMETERS
from .joint_input import JointInput
from .recorder import PARAMETERS as Recorder_PARAMETERS
from .recorder import Recorder
from .runtime import StopSignals, run_nodes
from .winch_sim import PARAMETERS as WinchSim_PARAMETERS
from .winch_sim import WinchSim


@common.released_if_construction_fails
class ChangeListener(Node):
    """Collects the ConfigurationChange messages (TRANSIENT_LOCAL: also those sent before it joined)."""

    def __init__(self, **kwargs: object) -> None:
        super().__init__("change_listener", **kwargs)  # type: ignore[arg-type]
        self.changes: list[ConfigurationChange] = []
        self.sub = self.create_subscription(
            ConfigurationChange, common.TOPIC_CHANGE, self._on_change, common.latched_qos(1000)
        )

    def _on_change(self, msg: ConfigurationChange) -> None:
        self.changes.append(msg)


def build_parser() -> argparse.ArgumentParser:
    """The ``bringup`` argument parser (the nodes' main parameters as options)."""
    p = argparse.ArgumentParser(prog="bringup", description=__doc__.split("\n\n")[0])
    p.add_argument("--case", default=None, help="case file (default params/paper_case.yaml)")
    sim = WinchSimParams()  # the defaults of winch_sim's parameters that options set
    p.add_argument("--duration", type=float, default=None, help=f"simulated seconds (default {sim.duration:g})")
    p.add_argument("--rate", type=float, default=None,
                   help=f"real-time factor; 0 = as fast as the certifier keeps up (default {sim.rate:g})")
    p.add_argument("--max-in-flight", type=int, default=None,
                   help=f"flow-control window, segments (default {sim.max_in_flight})")
    p.add_argument("--bag", default="", help="bag folder to write (default bags/rosbag2_<date-time>)")
    p.add_argument("--output", choices=WinchSimParams.SETTINGS["output"].one_of, default=sim.output,
                   help=f"winch_sim's output: winch_state or standard (JointState + velocity commands, "
                   f"converted by a joint_input node; default {sim.output})")
    p.add_argument("--no-record", action="store_true", help="do not run the recorder")
    p.add_argument("--no-table", action="store_true", help="do not print the configuration-change table")
    p.add_argument("--timeout", type=float, default=0.0, help="give up after this many wall seconds (0 = never)")
    common.add_executor_argument(p)
    common.add_case_arguments_help(p)
    return p


def _given(**values: object) -> list[Parameter]:
    """Parameter overrides for the options given (None: not given, the node's default or a
    ``-p`` / parameter file value applies)."""
    return [Parameter(name, value=v) for name, v in values.items() if v is not None]


def main(args: Sequence[str] | None = None) -> int:
    """Exit code 0 when every segment is certified, 1 on --timeout, 2 on a bad parameter or
    file, 130 / 143 after SIGINT / SIGTERM (the bag is closed and the report printed)."""
    opts, ros_args = build_parser().parse_known_args(list(sys.argv[1:] if args is None else args))
    # the process's life (stop signals armed before rclpy.init, errors at start, the close) is
    # every executable's: runtime.run_nodes
    return run_nodes("bringup", ros_args, lambda nodes, context: _build(nodes, context, opts),
                            lambda nodes, stop: _run(nodes, stop, opts), context=Context())


def _build(nodes: list[Node], context: Context, opts: argparse.Namespace) -> None:
    """The nodes of the demo, appended to ``nodes`` as they are built: the change listener, the
    certifier, the recorder (unless ``--no-record``), joint_input (``--output standard``) and
    winch_sim, last."""
    # ROS arguments (-p, --params-file) go to every node: a parameter is refused only if no
    # node of the three declares it, and goes to each node that does
    shared = {*Certifier_PARAMETERS, *WinchSim_PARAMETERS, *Recorder_PARAMETERS, *JointInput_PARAMETERS}
    nodes.append(ChangeListener(context=context))
    nodes.append(Certifier(context=context, shared_parameters=shared, parameter_overrides=_given(case_file=opts.case)))
    recorder = None
    if not opts.no_record:
        recorder = Recorder(context=context, shared_parameters=shared,
                            parameter_overrides=_given(output=opts.bag or None))
        nodes.append(recorder)
    if opts.output == "standard":
        nodes.append(JointInput(context=context, shared_parameters=shared,
                                parameter_overrides=_given(case_file=opts.case)))
    nodes.append(WinchSim(context=context, shared_parameters=shared, parameter_overrides=[
        *_given(case_file=opts.case, rate=None if opts.rate is None else float(opts.rate),
                duration=None if opts.duration is None else float(opts.duration),
                max_in_flight=opts.max_in_flight),
        Parameter("wait_for_certifiers", value=1),
        Parameter("wait_for_recorder", value=recorder is not None),
        Parameter("output", value=opts.output),
    ]))


def _run(nodes: list[Node], stop: StopSignals, opts: argparse.Namespace) -> int:
    """Spin the nodes until every segment is published and certified (or ``--timeout``, or a stop
    signal), let the last messages reach the recorder and the listener, close the bag and print
    the report; returns the exit code."""
    listener, certifier, sim = nodes[0], nodes[1], nodes[-1]
    assert isinstance(listener, ChangeListener) and isinstance(certifier, Certifier) and isinstance(sim, WinchSim)
    recorder = next((n for n in nodes if isinstance(n, Recorder)), None)
    joints = next((n for n in nodes if isinstance(n, JointInput)), None)
    context = certifier.context
    status = 0
    common.freeze_gc()
    executor = common.make_executor(opts.executor, context)
    for n in nodes:
        executor.add_node(n)
    t0 = time.monotonic()
    done = 0.0
    try:
        while context.ok() and not stop.requested and not (sim.all_acknowledged and certifier.idle):
            executor.spin_once(timeout_sec=0.05)
            if opts.timeout and time.monotonic() - t0 > opts.timeout:
                print(f"[bringup] timeout after {opts.timeout} s", file=sys.stderr)
                status = 1
                break
        done = time.monotonic()
        # let the last messages reach the recorder and the listener
        t_end = time.monotonic() + 2.0
        while context.ok() and not stop.requested and time.monotonic() < t_end:
            executor.spin_once(timeout_sec=0.05)
            recorded = recorder is None or all(recorder.counts.get(t, 0) >= c
                                               for t, c in _published(sim, certifier, joints))
            if recorded and len(listener.changes) >= certifier.events:
                break
    except ExternalShutdownException:
        pass
    if stop.received is not None:
        status = 128 + int(stop.received)
    done = done or time.monotonic()
    if recorder is not None:
        recorder.close()
    wall = done - sim.started_at if sim.started_at is not None else 0.0
    _report(sim, certifier, recorder, listener, opts, wall, joints)
    return status


def _published(sim: WinchSim, certifier: Certifier, joints: JointInput | None = None) -> list[tuple[str, int]]:
    counts = dict(sim.counts)
    if joints is not None:
        counts[common.TOPIC_WINCH_STATE] = counts.get(common.TOPIC_WINCH_STATE, 0) + joints.segments_published
    for k, v in certifier.counts.items():
        counts[k] = counts.get(k, 0) + v
    out = []
    for k, v in counts.items():
        name = k if k.startswith("/") else "/" + k
        out.append((name, v))
    return out


def _report(sim: WinchSim, certifier: Certifier, recorder: Recorder | None,
            listener: ChangeListener, opts: argparse.Namespace, wall: float, joints: JointInput | None = None) -> None:
    n = certifier.certified
    sim_s = certifier.last_t_end
    mon = certifier.stream
    print(f"[bringup] {sim.published} segments published, {n} certified ({sim_s:.4f} s simulated) "
          f"in {wall:.2f} s wall: real-time factor {sim_s / wall if wall > 0 else 0.0:.4f}")
    accounted = n + mon.rejected + mon.missing
    print(f"[bringup] accounting: {certifier.received} received by the certifier, {n} certified, "
          f"{mon.rejected} rejected (GAP), {mon.missing} missing (GAP), {mon.duplicates} duplicates ignored, "
          f"{certifier.segments_dropped} dropped (queue full), {certifier.segments_behind()} still waiting: "
          f"{accounted} of {sim.published} accounted for, {max(0, sim.published - accounted)} unaccounted")
    if n:
        print(f"[bringup] lag behind the winch (reception -> CableState published): mean "
              f"{certifier.latency_sum / n * 1e3:.1f} ms, max {certifier.latency_max * 1e3:.1f} ms; "
              f"processing mean {certifier.processing_sum / n * 1e3:.1f} ms, "
              f"max {certifier.processing_max * 1e3:.1f} ms")
    print(f"[bringup] gaps {certifier.gaps}, faults {certifier.faults}, configuration changes {certifier.events}")
    if joints is not None:
        faults = ", ".join(f"{k} {v}" for k, v in sorted(joints.faults.items())) or "none"
        print(f"[bringup] joint_input: {joints.samples_received} JointStates, {joints.commands_received} commands "
              f"received, {joints.segments_published} segments published; faults: {faults}")
    if recorder is not None:
        print(f"[bringup] bag {recorder.output}: {recorder.writer.message_count} messages")
        for topic, count in sorted(_published(sim, certifier, joints)):
            kept = recorder.counts.get(topic, 0)
            print(f"[bringup]   {topic}: {count} published, {kept} recorded"
                  + (f", {count - kept} LOST" if kept < count else ""))
    if not opts.no_table:
        print("\nConfiguration changes as published on configuration_change:\n")
        changes = listener.changes
        if not changes:
            print("(no configuration change)")
        else:
            print(configuration_table(changes[0].configuration_before,
                                      [(c.t_lower, c.configuration_after) for c in changes]))
        for c in changes:
            print(change_line(c.t_lower, c.t_upper, c.configuration_before, c.configuration_after,
                              CAUSE_NAMES.get(c.cause, f"#{c.cause}"), c.cable, c.certified, c.reason,
                              list(c.cables_taut), list(c.cables_slack)))


if __name__ == "__main__":
    sys.exit(main())
