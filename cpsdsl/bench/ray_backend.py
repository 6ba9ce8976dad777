"""`cpsdsl bench --backend ray`: the same trials on a Ray cluster.

Ray is an optional extra (`pip install 'cpsdsl[ray]'`), imported only here.
The contract is the local backend's (`trials.run_batch`): every trial ends as
exactly one call of `on_row`, in this process, as results arrive, so the
driver alone writes trials.jsonl and a row does not depend on the backend,
the number of workers or the order of completion.  A trial runs the very
function a local worker runs (`trials.run_trial`) in a Ray task; the task's
run directory is written where the worker runs, so a multi-node cluster
needs DIR on a shared filesystem and cpsdsl installed on every node.

Failure semantics, as local: a trial still running `timeout_s` after it
started is cancelled (its worker killed) and recorded as a timeout; a worker
or node that dies is a crashed row (re-run by `--resume`); Ctrl-C cancels
every outstanding task and leaves the rows already written, and so does SIGTERM
(the caller's handler, which `ray.init` would replace, is kept).  Only as many
tasks as the cluster has slots are in flight, so a task's clock starts when
it starts, not when it was queued.
"""

from __future__ import annotations

import os
import signal
import time
from collections import deque

from ..diagnostics import InputError
from .rows import make_row
from .trials import Config, Trial, run_trial


def _run(trial: Trial, cfg: Config) -> dict:
    """A trial inside a Ray worker: exactly what a local worker does."""
    return run_trial(trial, cfg)


def run_batch_ray(trials: list[Trial], cfg: Config, timeout_s: float, on_row, address: str | None = None,
                  cpus_per_trial: float = 1.0, log=print) -> None:
    """Run `trials` as Ray tasks (on `address`, or a local cluster started for the batch)."""
    if not trials:
        return
    try:
        import ray
        from ray.exceptions import RayError
    except ImportError:
        raise InputError("--backend ray needs Ray: pip install 'cpsdsl[ray]'") from None
    started_here = not ray.is_initialized()
    if started_here:
        begin = time.monotonic()
        sigterm = signal.getsignal(signal.SIGTERM)
        try:
            if address:
                ray.init(address=address, log_to_driver=False, configure_logging=False)
            else:
                ray.init(address="local", num_cpus=os.cpu_count() or 1, include_dashboard=False,
                         log_to_driver=False, configure_logging=False)  # its own, even if another is running
        except (ConnectionError, RuntimeError, ValueError) as e:
            raise InputError(f"ray: cannot reach a cluster at {address or 'a new local cluster'}: {e}") from None
        finally:  # ray.init makes SIGTERM a bare sys.exit(15): the caller's handler (the bench's: exit 143) stays
            signal.signal(signal.SIGTERM, sigterm)
        where = address or "a local cluster"
        log(f"ray: {where} with {ray.cluster_resources().get('CPU', 0):g} CPUs, "
            f"ready in {time.monotonic() - begin:.1f} s")
    slots = max(1, int(ray.cluster_resources().get("CPU", 1) // cpus_per_trial))
    task = ray.remote(max_retries=0)(_run).options(num_cpus=cpus_per_trial)
    pending = deque(trials)
    running: dict = {}  # ObjectRef -> (trial, start)
    try:
        while pending or running:
            while pending and len(running) < slots:
                t = pending.popleft()
                running[task.remote(t, cfg)] = (t, time.monotonic())
            deadline = min(start for _, start in running.values()) + timeout_s
            ready, _ = ray.wait(list(running), num_returns=1, timeout=max(0.0, deadline - time.monotonic()))
            for ref in ready:
                t, start = running.pop(ref)
                try:
                    row = ray.get(ref)
                except RayError as e:  # the worker or its node died, or the task could not run
                    row = make_row(t, "crashed", wall_s=time.monotonic() - start,
                                   error=f"ray: {type(e).__name__}: {_first_line(e)}")
                on_row(row)
            now = time.monotonic()
            for ref, (t, start) in list(running.items()):
                if now - start >= timeout_s:
                    ray.cancel(ref, force=True)
                    del running[ref]
                    on_row(make_row(t, "timeout", wall_s=now - start, error=f"killed after {timeout_s:g} s"))
    finally:
        for ref in running:  # Ctrl-C or an error: nothing is left running on the cluster
            ray.cancel(ref, force=True)
        if started_here:
            ray.shutdown()


def _first_line(e: Exception) -> str:
    text = str(e).strip().splitlines()
    return text[0] if text else ""
