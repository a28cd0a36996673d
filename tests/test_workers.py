"""Environment workers: a worker whose learner is gone (killed: its end of the pipe closed)
exits quietly with status 0 instead of printing a ConnectionResetError traceback."""

from __future__ import annotations

import multiprocessing

from workbench.control.workers import _serve


def test_a_worker_exits_quietly_when_the_learner_is_gone():
    context = multiprocessing.get_context("spawn")
    learner_end, worker_end = context.Pipe()
    worker = context.Process(target=_serve, args=(worker_end, "ostrich/neck_reach", [0], None))
    worker.start()
    worker_end.close()
    first = learner_end.recv()  # the worker's first observations: it is serving
    assert len(first) > 0
    learner_end.close()  # as if the learner were killed
    worker.join(timeout=300)  # a bound, not a wait: it leaves as soon as it sees the pipe closed
    assert worker.exitcode == 0
