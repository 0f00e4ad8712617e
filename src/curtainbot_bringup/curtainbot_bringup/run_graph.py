"""Console script `run_graph`: start a graph here without launch, as its launch file would.

    run_graph sim --record runs/x --set planner.rate=50.0 --log-dir runs/x/logs
    run_graph robot --dry-run          # print the command lines only

Exit status: 0 when the graph was stopped (SIGINT, SIGTERM or SIGHUP to run_graph) and
every process stopped cleanly on the SIGINT it was sent; 1 when a required process exited
(its name and status are printed) or a process needed SIGTERM or more; 2 when the graph
cannot be started (a missing executable or parameter file, a bad override), before any
process starts.
"""

from __future__ import annotations

import argparse
import logging
import shlex
import signal
import sys
import threading
from pathlib import Path

from curtainbot_bringup.commands import SIGINT_TIMEOUT, SIGTERM_TIMEOUT
from curtainbot_bringup.exceptions import GraphError
from curtainbot_bringup.graph import GRAPHS, build_graph
from curtainbot_bringup.runner import GraphRunner

logger = logging.getLogger("curtainbot_bringup.run_graph")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="run_graph", description=__doc__.split("\n")[0])
    parser.add_argument("graph", choices=sorted(GRAPHS), help="the graph of curtainbot_bringup.graph to start")
    parser.add_argument("--record", metavar="DIR", help="add the bag recorder, writing to DIR")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NODE.PARAM=VALUE",
        help="override a node's parameter (YAML value), e.g. planner.rate=50.0; repeatable",
    )
    parser.add_argument("--log-dir", type=Path, help="also write each process's output to DIR/<process>.log")
    parser.add_argument("--sigint-timeout", type=float, default=SIGINT_TIMEOUT, help="[s] SIGINT -> SIGTERM")
    parser.add_argument("--sigterm-timeout", type=float, default=SIGTERM_TIMEOUT, help="[s] SIGTERM -> SIGABRT")
    parser.add_argument("--dry-run", action="store_true", help="print the command lines and exit")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="[run_graph] %(message)s", stream=sys.stderr)
    stop = threading.Event()
    received: list[int] = []

    def on_signal(number: int, _frame) -> None:
        received.append(number)
        stop.set()

    # The processes have sessions of their own (no terminal signals reach them): a closed
    # terminal (SIGHUP) stops them through here too.
    for number in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(number, on_signal)
    try:
        graph = build_graph(args.graph, record=args.record, overrides=args.set)
        runner = GraphRunner(
            graph, log_dir=args.log_dir, sigint_timeout=args.sigint_timeout, sigterm_timeout=args.sigterm_timeout
        )
    except GraphError as error:
        logger.error("cannot start the graph:\n  %s", "\n  ".join(error.problems))
        return 2
    if args.dry_run:
        for command in runner.commands:
            print(f"{command.name}: {shlex.join(command.argv)}")
        return 0
    try:
        runner.start()
        logger.info("graph '%s' running; SIGINT or SIGTERM stops it", graph.name)
        runner.wait(stop_event=stop)
    except GraphError as error:
        logger.error("%s", error)
        return 2
    finally:
        if received:
            logger.info("%s received: stopping the graph", signal.Signals(received[0]).name)
        runner.stop()
    if runner.failure is not None:
        logger.error("graph '%s' failed: %s", graph.name, runner.failure.describe())
        return 1
    # Processes the stop had to signal; a process that is not required and ended by itself
    # was reported when it ended.
    unclean = [exit for exit in runner.exits.values() if exit.signal_sent is not None and not exit.clean]
    if unclean:
        logger.error("graph '%s' did not stop cleanly: %s", graph.name, "; ".join(e.describe() for e in unclean))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
