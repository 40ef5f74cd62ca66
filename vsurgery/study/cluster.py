"""Where a study's runs are computed: in the study's own process (the default), or on a
Dask cluster (`dask.distributed`), an existing one or one the study starts.

A cluster computes each run that is not in the cache as one task (`compute_run`): the
worker plans the construct, builds, solves and evaluates it in a scratch folder of its own,
and returns the run's files; the study writes them into its cache as each task finishes,
so that an interrupted study keeps every run that came back. A worker needs what the study
needs: vsurgery and the same plugins installed, and the study's folder (its plan files) at
the same path, as on a cluster with a shared file system. A cluster the study starts
(`Cluster.workers`) runs on this machine, its scheduler listening on loopback only.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from vsurgery.errors import InputError

#: Seconds to wait for an existing scheduler to answer.
CONNECT_TIMEOUT_S = 30


@dataclass(frozen=True)
class Cluster:
    """A Dask cluster for a study's runs: the `address` of an existing scheduler
    (``tcp://HOST:PORT``), or `workers` local worker processes started for the study (one
    thread each: a run's linear solves use the machine's cores through BLAS). `blocked`
    names the plugins the workers leave out, as the study's own process does (``--block``).
    """

    address: str | None = None
    workers: int | None = None
    blocked: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if (self.address is None) == (self.workers is None):
            raise InputError("a cluster is either a scheduler's address or a number of workers")
        if self.workers is not None and not 1 <= self.workers <= 256:
            raise InputError(f"--workers {self.workers}: expected 1 to 256")
        if self.address is not None and "://" not in self.address:
            raise InputError(
                f"--scheduler {self.address!r}: expected a scheduler's address, tcp://HOST:PORT"
            )

    @contextlib.contextmanager
    def client(self) -> Iterator[Any]:
        """Yield a `distributed.Client` of the cluster, closed (with a cluster the study
        started) on leaving."""
        try:
            import distributed
        except ImportError:  # pragma: no cover - distributed is a dependency
            raise InputError(
                "a Dask cluster needs dask.distributed: pip install distributed"
            ) from None
        if self.address is not None:
            try:
                client = distributed.Client(self.address, timeout=CONNECT_TIMEOUT_S)
            except OSError as exc:
                raise InputError(
                    f"no Dask scheduler answered at {self.address} within "
                    f"{CONNECT_TIMEOUT_S} s ({exc})"
                ) from None
            with client:
                yield client
            return
        with (
            distributed.LocalCluster(
                n_workers=self.workers,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                # the scheduler's HTTP server (health, metrics; a dashboard where bokeh is
                # installed) on loopback too, on a free port: left to its default 8787,
                # a second study on the machine warned that the port was taken
                dashboard_address="127.0.0.1:0",
            ) as cluster,
            distributed.Client(cluster) as client,
        ):
            yield client
