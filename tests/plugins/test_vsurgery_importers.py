"""The `vsurgery_importers` hook: a third party's importer is found and picked."""


def test_a_third_party_importer(registry_with, tmp_path):
    registry = registry_with("""
        from vsurgery import hookimpl
        from vsurgery.plugins.types import Importer

        @hookimpl
        def vsurgery_importers():
            yield Importer(name="acme-scan", description="Acme scanner export",
                           load=lambda source: {"source": source},
                           accepts=lambda source: str(source).endswith(".acme"))
        """)
    importer = registry.importer("acme-scan")
    assert importer.accepts(tmp_path / "hand.acme") and not importer.accepts("hand.stl")
    assert importer.load("hand.acme") == {"source": "hand.acme"}


def test_the_shipped_wrist_is_an_installed_importer(installed_registry):
    importer = installed_registry.importer("wrist")
    assert (
        installed_registry.entries(type(importer))["wrist"].distribution.name == "vsurgery-wrist"
    )
    assert all(importer.accepts(s) for s in ("wrist", "wrist-right", "wrist-left"))
    assert not importer.accepts("wrist.stl")


def test_load_anatomy_picks_the_importer_that_accepts_the_source(
    installed_registry, shipped_wrist
):
    from vsurgery.anatomy.load import find_importer

    assert find_importer("wrist", installed_registry).name == "wrist"
    assert shipped_wrist.metadata["importer"] == "wrist"
    assert shipped_wrist.metadata["model_derived"] is True
    assert any("Holzbaur" in credit for credit in shipped_wrist.metadata["credits"])


def test_an_unreadable_source_names_the_importers(installed_registry, tmp_path, monkeypatch):
    import pytest

    from vsurgery.anatomy.load import load_anatomy
    from vsurgery.errors import InputError

    monkeypatch.chdir(tmp_path)
    (tmp_path / "hand.xyz").write_text("a scan in a format no importer reads\n")
    with pytest.raises(
        InputError, match=r"hand\.xyz: no installed importer reads \.xyz files.*installed: .*wrist"
    ):
        load_anatomy("hand.xyz", installed_registry)
    (tmp_path / "scans").mkdir()
    with pytest.raises(InputError, match=r"scans: the folder holds no surface file \(\.stl"):
        load_anatomy("scans", installed_registry)
    # A path that is not there says so, not that no importer reads it.
    with pytest.raises(InputError, match=r"^scans/patient7: no such file or folder$"):
        load_anatomy("scans/patient7", installed_registry)
    with pytest.raises(InputError, match=r"no importer reads 'wirst'.*installed: .*wrist"):
        load_anatomy("wirst", installed_registry)


def test_the_builtin_importers_pick_their_sources(registry, tmp_path):
    # Built-in plugins only: the surface-folder and label-map importers of the core.
    from vsurgery.anatomy.load import find_importer

    assert registry.names(type(registry.importer("surface-folder"))) == [
        "label-map",
        "surface-folder",
    ]
    (tmp_path / "lunate.stl").write_text("solid x\nendsolid x\n")
    (tmp_path / "hand.nii.gz").write_bytes(b"\0")
    assert find_importer(tmp_path, registry).name == "surface-folder"
    assert find_importer(tmp_path / "hand.nii.gz", registry).name == "label-map"
    assert not registry.importer("label-map").accepts(str(tmp_path / "missing.nrrd"))
    assert not registry.importer("surface-folder").accepts(str(tmp_path / "hand.nii.gz"))
