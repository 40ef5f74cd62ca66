"""The registry facade: lookups by name, duplicates, unknown names, broken plugins."""

from __future__ import annotations

import pytest

from vsurgery import __version__
from vsurgery.errors import PluginError, UnknownNameError
from vsurgery.plugins.manager import get_plugin_manager
from vsurgery.plugins.registry import Registry
from vsurgery.plugins.types import ImplantFamily, Importer, MaterialModel

PLATES = """
from vsurgery import hookimpl
from vsurgery.plugins.types import ImplantFamily

@hookimpl
def vsurgery_implants():
    for name in {names!r}:
        yield ImplantFamily(name=name, description="test plate", build=lambda anatomy: None)
"""


def test_lookup_returns_the_descriptor(registry):
    material = registry.material_model("linear-elastic")
    assert isinstance(material, MaterialModel)
    assert [p.name for p in material.parameters] == ["E", "nu"]


def test_unknown_name_lists_known_names_closest_first(installed_registry):
    with pytest.raises(UnknownNameError) as caught:
        installed_registry.implant("dorsal-spyder")
    message = str(caught.value)
    assert message.startswith("unknown implant 'dorsal-spyder'; did you mean 'dorsal-spider'?")
    known = message.split("known implants: ")[1]
    assert known.split(", ")[:2] == ["dorsal-spider", "radial-offset"]


def test_unknown_name_when_nothing_is_installed(registry):
    with pytest.raises(UnknownNameError, match="no implants are installed"):
        registry.implant("dorsal-spider")


def test_two_plugins_claiming_one_name_name_both_distributions(make_distribution):
    make_distribution(
        "acme-plates",
        "1.0",
        {"acme": "acme_mod"},
        {"acme_mod": PLATES.format(names=["t-plate", "acme-only"])},
    )
    make_distribution(
        "rival-plates",
        "3.2",
        {"rival": "rival_mod"},
        {"rival_mod": PLATES.format(names=["t-plate"])},
    )
    registry = Registry(get_plugin_manager(autoload=True))
    with pytest.raises(PluginError) as caught:
        registry.implant("acme-only")
    message = str(caught.value)
    assert "implant 't-plate'" in message
    assert "acme-plates 1.0" in message and "rival-plates 3.2" in message


def test_blocking_one_of_two_resolves_a_duplicate(make_distribution):
    make_distribution(
        "acme-plates", "1.0", {"acme": "acme_mod"}, {"acme_mod": PLATES.format(names=["t-plate"])}
    )
    make_distribution(
        "rival-plates",
        "3.2",
        {"rival": "rival_mod"},
        {"rival_mod": PLATES.format(names=["t-plate"])},
    )
    registry = Registry(get_plugin_manager(blocked=["rival"], autoload=True))
    assert isinstance(registry.implant("t-plate"), ImplantFamily)
    assert registry.entries(ImplantFamily)["t-plate"].distribution.name == "acme-plates"


def test_unknown_name_mentions_plugins_that_failed_to_import(make_distribution):
    make_distribution(
        "broken-plates",
        "0.1",
        {"broken": "broken_plates_mod"},
        {"broken_plates_mod": "import no_such_module_anywhere\n"},
    )
    registry = Registry(get_plugin_manager(autoload=True))
    with pytest.raises(UnknownNameError) as caught:
        registry.implant("broken-plate")
    assert "'broken' from broken-plates 0.1 failed to import" in str(caught.value)
    assert "No module named 'no_such_module_anywhere'" in str(caught.value)
    # The installed plates still load beside the broken plugin.
    assert "dorsal-spider" in registry.names(ImplantFamily)


def test_a_plugin_yielding_the_wrong_type_is_named(make_distribution):
    make_distribution(
        "mixed-up",
        "1.0",
        {"mixed": "mixed_mod"},
        {
            "mixed_mod": """
        from vsurgery import hookimpl
        from vsurgery.plugins.types import MaterialModel

        @hookimpl
        def vsurgery_implants():
            yield MaterialModel(name="steel", description="not an implant")
        """
        },
    )
    registry = Registry(get_plugin_manager(autoload=True))
    with pytest.raises(PluginError, match=r"'mixed' \(mixed-up 1.0\) yielded MaterialModel"):
        registry.names(ImplantFamily)


def test_a_plugin_whose_hook_raises_is_named(make_distribution):
    make_distribution(
        "buggy",
        "1.0",
        {"buggy": "buggy_mod"},
        {
            "buggy_mod": """
        from vsurgery import hookimpl

        @hookimpl
        def vsurgery_solvers():
            raise ZeroDivisionError("oops")
        """
        },
    )
    registry = Registry(get_plugin_manager(autoload=True))
    with pytest.raises(PluginError, match=r"'buggy' \(buggy 1.0\) failed in vsurgery_solvers"):
        registry.solver("embedded")


def test_unknown_name_without_a_close_match_still_reads_as_a_sentence(registry):
    with pytest.raises(UnknownNameError) as caught:
        registry.material_model("unobtainium-foam")
    assert str(caught.value).startswith(
        "unknown material model 'unobtainium-foam'; known material models: "
    )


WRAPPER = """
from vsurgery import hookimpl
from vsurgery.plugins.types import ImplantFamily

@hookimpl(wrapper=True)
def vsurgery_implants():
    results = yield
    kept = [[f for f in yielded if f.name != "radial-offset"] for yielded in results]
    made = ImplantFamily(name="wrapped-plate", description="made by a wrapper",
                         build=lambda construct, placement: None)
    return [*kept, [made]]
"""


def test_the_hook_is_called_through_pluggy_so_a_wrapper_shapes_it(make_distribution):
    make_distribution("plate-filter", "2.0", {"filter": "filter_mod"}, {"filter_mod": WRAPPER})
    registry = Registry(get_plugin_manager(autoload=True))
    entries = registry.entries(ImplantFamily)
    assert "radial-offset" not in entries
    # Each descriptor still knows its plugin: the implementation's, or the wrapper's.
    assert entries["dorsal-spider"].plugin == "fca-plates"
    assert entries["dorsal-spider"].distribution.name == "vsurgery-fca-plates"
    assert entries["wrapped-plate"].plugin == "filter"
    assert str(entries["wrapped-plate"].distribution) == "plate-filter 2.0"


def test_an_old_style_wrapper_that_adds_a_descriptor_is_named(make_distribution):
    make_distribution(
        "old-wrapper",
        "1.0",
        {"old": "old_mod"},
        {
            "old_mod": """
        from vsurgery import hookimpl
        from vsurgery.plugins.types import ImplantFamily

        @hookimpl(hookwrapper=True)
        def vsurgery_implants():
            outcome = yield
            made = ImplantFamily(name="old-plate", description="?", build=lambda c, p: None)
            outcome.force_result([*outcome.get_result(), [made]])
        """
        },
    )
    registry = Registry(get_plugin_manager(autoload=True))
    with pytest.raises(PluginError, match=r"hook wrapper of vsurgery_implants \('old'\)"):
        registry.names(ImplantFamily)


IMPORTER = """
from vsurgery import hookimpl
from vsurgery.plugins.types import Importer

@hookimpl({order})
def vsurgery_importers():
    yield Importer(name="{name}", description="takes anything", load=lambda source: source,
                   accepts=lambda source: True)
"""


@pytest.mark.parametrize(
    ("order", "folder_goes_to"),
    [("", "any-source"), ("trylast=True", "surface-folder")],
)
def test_importers_are_asked_in_pluggy_order(make_distribution, tmp_path, order, folder_goes_to):
    # Plugins registered later are called first (the installed importer before the
    # built-ins) unless they ask to come last.
    from vsurgery.anatomy.load import find_importer

    make_distribution(
        "any-source",
        "1.0",
        {"any": "any_mod"},
        {"any_mod": IMPORTER.format(order=order, name="any-source")},
    )
    registry = Registry(get_plugin_manager(autoload=True))
    (tmp_path / "lunate.stl").write_text("solid x\nendsolid x\n")
    assert find_importer(tmp_path, registry).name == folder_goes_to
    assert find_importer("hand.xyz", registry).name == "any-source"
    names = [d.name for d in registry.descriptors(Importer)]
    first = names.index("any-source") < names.index("surface-folder")
    assert first is not bool(order)
    assert registry.names(Importer) == sorted(names)


def test_a_plugin_that_imports_a_built_in_hook_is_a_duplicate_naming_both(make_distribution):
    # pluggy registers every hook function a module holds, imported ones too.
    make_distribution(
        "copycat",
        "1.0",
        {"copycat": "copycat_mod"},
        {"copycat_mod": "from vsurgery.fe.materials import vsurgery_materials\n"},
    )
    registry = Registry(get_plugin_manager(autoload=True))
    with pytest.raises(PluginError) as caught:
        registry.names(MaterialModel)
    message = str(caught.value)
    assert "two plugins provide the material model 'linear-elastic'" in message
    assert "'copycat' (copycat 1.0)" in message
    assert f"'vsurgery.fe.materials' (vsurgery {__version__})" in message
