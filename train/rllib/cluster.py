"""Start or join Ray for a training run, failing fast and by name instead of hanging.

``ray.init(address=...)`` towards a host that does not answer waits for a long GCS timeout,
and an env-runner actor that no node can place waits forever; both are checked here first:
a TCP probe of the address (``PROBE_TIMEOUT_S``) and the cluster's CPUs against the runners.
"""

from __future__ import annotations

import os
import socket
from typing import Any

from run_tools.errors import UsageError

#: Ray starts its workers at nice 15 (so that its daemons stay responsive); on a machine
#: shared with other jobs nice-15 env runners lose the CPU to everything else, so a local
#: instance starts them at the priority of SB3's SubprocVecEnv workers (override: set the
#: variable yourself; a cluster started with ``ray start`` keeps its own setting).
LOCAL_WORKER_NICENESS = "0"
#: Seconds to wait for the head node's port to accept a TCP connection.
PROBE_TIMEOUT_S = 5.0
DEFAULT_GCS_PORT = 6379
RAY_CLIENT_PREFIX = "ray://"


def parse_address(address: str) -> tuple[str, int] | None:
    """``(host, port)`` to probe for ``HOST[:PORT]`` / ``ray://HOST:PORT``; None for auto."""
    if address == "auto":
        return None
    rest = address[len(RAY_CLIENT_PREFIX):] if address.startswith(RAY_CLIENT_PREFIX) \
        else address
    host, sep, port = rest.rpartition(":")
    if not sep:
        host, port = rest, str(DEFAULT_GCS_PORT)
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise UsageError(f"--address {address!r} is not auto, HOST:PORT or ray://HOST:PORT")
    return host.strip("[]"), int(port)


def probe(address: str, timeout_s: float = PROBE_TIMEOUT_S) -> None:
    """Raise a UsageError naming ``address`` unless its port accepts a TCP connection."""
    target = parse_address(address)
    if target is None:
        return
    try:
        with socket.create_connection(target, timeout=timeout_s):
            pass
    except OSError as exc:
        raise UsageError(
            f"--address {address}: cannot reach a Ray head node at {target[0]}:{target[1]} "
            f"within {timeout_s:g} s ({exc.strerror or type(exc).__name__}); start one with "
            "'ray start --head' there, or leave --address out for a local Ray instance"
        ) from None


def start_ray(address: str | None) -> dict[str, Any]:
    """Join ``address`` or start a local instance sized to this machine; return a summary."""
    import ray

    if address is None:
        os.environ.setdefault("RAY_worker_niceness", LOCAL_WORKER_NICENESS)
        num_cpus = int(local_cpus())
        # address="local": a new instance even when `ray start` ran on this node (plain
        # ray.init() would join that cluster, or a dead one left in /tmp/ray).
        ray.init(address="local", num_cpus=num_cpus, include_dashboard=False,
                 log_to_driver=True, configure_logging=True, logging_level="WARNING")
        return {"address": "local", "cpus": float(num_cpus)}
    probe(address)
    try:
        ray.init(address=address, log_to_driver=True, logging_level="WARNING")
    except (ConnectionError, RuntimeError, ValueError) as exc:
        msg = " ".join(str(exc).split())[:300]
        hint = ""
        if address != "auto" and os.environ.get("RAY_AUTH_MODE", "").lower() != "token":
            hint = ("; Ray clusters use token authentication by default, and with an explicit "
                    "address the driver needs RAY_AUTH_MODE=token and the cluster's token "
                    "(~/.ray/auth_token or RAY_AUTH_TOKEN, see 'ray get-auth-token')")
        raise UsageError(f"--address {address}: cannot join the Ray cluster ({msg}){hint}"
                         ) from None
    return {"address": address, "cpus": float(ray.cluster_resources().get("CPU", 0.0))}


def local_cpus() -> float:
    """The CPUs of the local Ray instance that :func:`start_ray` starts without an address."""
    return float(os.cpu_count() or 1)


def check_placeable(num_env_runners: int, cpus: float, free: float | None = None,
                    cpus_per_runner: float = 1.0) -> None:
    """Refuse more env runners than ``cpus`` (or the ``free`` part of them) can place: RLlib
    would wait for the missing actors forever.

    The learner runs in this driver process, outside Ray's accounting, so every cluster CPU
    is available to runners.
    """
    needed = num_env_runners * cpus_per_runner
    if needed > cpus:
        raise UsageError(f"--num-env-runners {num_env_runners} needs {needed:g} CPUs but the "
                         f"Ray cluster has {cpus:g}; use at most {int(cpus // cpus_per_runner)} "
                         "or add nodes (ray start --address ...)")
    if free is not None and needed > free:
        raise UsageError(f"--num-env-runners {num_env_runners} needs {needed:g} CPUs but only "
                         f"{free:g} of the Ray cluster's {cpus:g} are free now (other jobs "
                         "hold the rest); use fewer runners or wait for them")


def free_cpus() -> float:
    """CPUs of the joined cluster that no task or actor holds right now."""
    import ray

    return float(ray.available_resources().get("CPU", 0.0))
