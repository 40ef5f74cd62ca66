"""The embedded solver: vsurgery's own implicit nonlinear FE solver (numpy, scipy, pyamg).

Registered as the built-in `vsurgery_solvers` plugin ``embedded``, the default back end: it
needs no external program. The solver itself is `vsurgery.solvers.embedded.solver`,
imported only when a model is solved.
"""

from __future__ import annotations

from collections.abc import Iterator

from vsurgery import __version__, hookimpl
from vsurgery.lazy import lazy
from vsurgery.plugins.types import Solver

NAME = "embedded"


def _version() -> str:
    return __version__


@hookimpl
def vsurgery_solvers() -> Iterator[Solver]:
    """Yield the embedded solver."""
    yield Solver(
        name=NAME,
        description="vsurgery's implicit nonlinear solver: quadratic tets and wedges, "
        "neo-Hookean, springs, ties, frictional contact (numpy, scipy, pyamg)",
        solve=lazy("vsurgery.solvers.embedded.solver:solve"),
        version=_version,
    )
