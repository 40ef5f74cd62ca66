"""The `vsurgery_solvers` hook: a third party's solver and its availability, and the
built-in embedded and CalculiX back ends."""

import pytest


def test_a_third_party_solver_says_why_it_cannot_run(registry_with):
    registry = registry_with("""
        from vsurgery import hookimpl
        from vsurgery.plugins.types import Solver

        @hookimpl
        def vsurgery_solvers():
            yield Solver(name="acme-fem", description="Acme FEM",
                         solve=lambda model, registry: None,
                         available=lambda: "acme-fem needs the ACME_HOME variable",
                         version=lambda: "7.1")
        """)
    solver = registry.solver("acme-fem")
    assert solver.available() == "acme-fem needs the ACME_HOME variable"
    assert solver.version() == "7.1"


def test_the_builtin_embedded_solver_runs_anywhere_and_solves_a_model(registry):
    # a 1 mm cube clamped at x = 0 and pulled by 5 N at x = 1: the clamp holds 5 N back
    import numpy as np

    from vsurgery import __version__
    from vsurgery.fe.meshes import box
    from vsurgery.fe.model import (
        Boundary,
        ElementBlock,
        FEModel,
        Material,
        NodalLoad,
        NodeSet,
        Section,
        Step,
    )

    embedded = registry.solver("embedded")
    assert embedded.available() is None
    assert embedded.version() == __version__
    nodes, conn = box((1.0, 1.0, 1.0), (1, 1, 1), "C3D10")
    pulled = np.flatnonzero(np.isclose(nodes[:, 0], 1.0))
    pull = NodalLoad("pull", pulled, np.tile([5.0 / len(pulled), 0.0, 0.0], (len(pulled), 1)))
    model = FEModel(
        nodes=nodes,
        blocks=(ElementBlock("cube", "C3D10", conn),),
        materials=(Material.linear_elastic("m", 1000.0, 0.3),),
        sections=(Section("cube", "m"),),
        node_sets=(NodeSet("clamp", np.flatnonzero(np.isclose(nodes[:, 0], 0.0))),),
        steps=(Step(boundaries=(Boundary("clamp"),), loads=(pull,)),),
    )
    solution = embedded.solve(model, registry=registry)
    assert solution.solver == "embedded"
    assert solution.reactions["clamp"] == pytest.approx([-5.0, 0.0, 0.0], abs=1e-9)


def test_builtin_calculix_back_end(registry, monkeypatch, tmp_path):
    calculix = registry.solver("calculix")
    assert "ccx" in calculix.description
    monkeypatch.setenv("VSURGERY_CCX", str(tmp_path / "missing"))
    assert "sudo apt-get install calculix-ccx" in calculix.available()
    assert calculix.version() == "not installed"
