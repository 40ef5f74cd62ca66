"""Look up plugin descriptors by name: ``registry.implant("dorsal-spider")``.

The registry calls each registration hook once, on first use, through pluggy
(``pm.hook.<name>()``: hook wrappers and ``tryfirst``/``trylast`` apply), and keeps the
descriptors in the order the call returned them (`Registry.descriptors`), each with the
plugin and distribution that yielded it (`PluginManager.plugin_that_yielded`; a descriptor
a hook wrapper made is its wrapper's). Two descriptors of one kind with one name are an
error naming both distributions; an unknown name is an error listing the known names,
closest match first, and the plugins that failed to import.

Make one registry where the work starts (the CLI makes it from its ``--block`` options) and
pass it down: every function that looks a plugin up takes it as an argument.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TypeVar

from vsurgery.errors import PluginError, UnknownNameError
from vsurgery.plugins.manager import Distribution, PluginManager, get_plugin_manager
from vsurgery.plugins.types import (
    HOOK_TYPES,
    Descriptor,
    ImplantFamily,
    Importer,
    JointModel,
    LigamentModel,
    LigamentSet,
    LoadCase,
    MaterialModel,
    Region,
    Reporter,
    Solver,
    StudyFile,
    SurgicalStep,
)

D = TypeVar("D", bound=Descriptor)

#: What each descriptor type is called in messages.
KIND_NAMES: dict[type[Descriptor], str] = {
    Region: "region",
    Importer: "importer",
    ImplantFamily: "implant",
    LigamentModel: "ligament model",
    LigamentSet: "ligament set",
    LoadCase: "load case",
    JointModel: "joint model",
    MaterialModel: "material model",
    SurgicalStep: "surgical step",
    Solver: "solver",
    Reporter: "reporter",
    StudyFile: "study",
}


@dataclass(frozen=True)
class Entry:
    """A descriptor with the plugin and distribution that provided it."""

    descriptor: Descriptor
    plugin: str
    distribution: Distribution


class Registry:
    """Descriptors of every installed plugin, by kind and name."""

    def __init__(self, manager: PluginManager | None = None) -> None:
        self.manager = manager if manager is not None else get_plugin_manager()
        self._entries: dict[type[Descriptor], dict[str, Entry]] = {}

    # -- lookups by kind ----------------------------------------------------------------
    def region(self, name: str) -> Region:
        """Return the anatomical region called `name`."""
        return self.get(Region, name)

    def default_region(self) -> Region | None:
        """Return the region an importer names bones by when it is told none: the first in
        hook order (a plugin registered later first), or None when none is installed."""
        return next(iter(self.descriptors(Region)), None)

    def importer(self, name: str) -> Importer:
        """Return the importer called `name`."""
        return self.get(Importer, name)

    def implant(self, name: str) -> ImplantFamily:
        """Return the implant family called `name`."""
        return self.get(ImplantFamily, name)

    def ligament_model(self, name: str) -> LigamentModel:
        """Return the ligament constitutive model called `name`."""
        return self.get(LigamentModel, name)

    def ligament_set(self, name: str) -> LigamentSet:
        """Return the ligament set called `name`."""
        return self.get(LigamentSet, name)

    def load_case(self, name: str) -> LoadCase:
        """Return the load case called `name`."""
        return self.get(LoadCase, name)

    def joint_model(self, name: str) -> JointModel:
        """Return the joint model called `name`."""
        return self.get(JointModel, name)

    def material_model(self, name: str) -> MaterialModel:
        """Return the material model called `name`."""
        return self.get(MaterialModel, name)

    def step(self, name: str) -> SurgicalStep:
        """Return the surgical step called `name`."""
        return self.get(SurgicalStep, name)

    def solver(self, name: str) -> Solver:
        """Return the solver back end called `name`."""
        return self.get(Solver, name)

    def reporter(self, name: str) -> Reporter:
        """Return the reporter called `name`."""
        return self.get(Reporter, name)

    def study(self, name: str) -> StudyFile:
        """Return the shipped study called `name`."""
        return self.get(StudyFile, name)

    def versions(self) -> dict[str, str]:
        """Return the version of every distribution that provides a registered plugin,
        by distribution name (what a result depends on besides its inputs)."""
        found = {}
        for name, _ in self.manager.list_name_plugin():
            distribution = self.manager.distribution_of(name)
            found[distribution.name] = distribution.version
        return dict(sorted(found.items()))

    # -- generic ------------------------------------------------------------------------
    def get(self, kind: type[D], name: str) -> D:
        """Return the descriptor of `kind` called `name`, or raise `UnknownNameError`."""
        entries = self.entries(kind)
        if name in entries:
            return entries[name].descriptor  # type: ignore[return-value]
        raise UnknownNameError(self._unknown_message(kind, name, sorted(entries)))

    def names(self, kind: type[Descriptor]) -> list[str]:
        """Return the names of every descriptor of `kind`, sorted."""
        return sorted(self.entries(kind))

    def descriptors(self, kind: type[D]) -> list[D]:
        """Return every descriptor of `kind` in the order the hook call returned them:
        pluggy's call order (plugins registered later first, ``tryfirst``/``trylast``
        respected), as a hook wrapper left it."""
        return [entry.descriptor for entry in self.entries(kind).values()]  # type: ignore[misc]

    def for_region(self, kind: type[D], region: str | None) -> D | None:
        """Return the first descriptor of `kind` (in hook order) made for the anatomical
        `region` (its ``region`` field: a `LigamentSet`, a `JointModel`), or None when
        none is or `region` is None or empty."""
        if not region:
            return None
        return next(
            (d for d in self.descriptors(kind) if getattr(d, "region", None) == region), None
        )

    def entries(self, kind: type[Descriptor]) -> dict[str, Entry]:
        """Return every descriptor of `kind` with its origin, keyed by name, in hook order."""
        if kind not in self._entries:
            self._entries[kind] = self._collect(kind)
        return self._entries[kind]

    def _collect(self, kind: type[Descriptor]) -> dict[str, Entry]:
        hook = _hook_of(kind)
        caller = getattr(self.manager.hook, hook)
        wrappers = ", ".join(
            repr(i.plugin_name) for i in caller.get_hookimpls() if i.wrapper or i.hookwrapper
        )
        entries: dict[str, Entry] = {}
        for yielded in caller():
            if not isinstance(yielded, list | tuple):  # only a wrapper can get this wrong
                raise PluginError(
                    f"a hook wrapper of {hook} ({wrappers}) returned {type(yielded).__name__} "
                    "among the results, where each implementation's list of descriptors belongs"
                )
            for descriptor in yielded:
                plugin = self.manager.plugin_that_yielded(descriptor)
                if plugin is None or not isinstance(descriptor, kind):
                    raise PluginError(
                        f"a hook wrapper of {hook} ({wrappers}) put {descriptor!r} into the "
                        f"results: expected a {kind.__name__}, added by a new-style wrapper "
                        "(@hookimpl(wrapper=True)) so that its plugin is known"
                    )
                origin = self.manager.distribution_of(plugin)
                if descriptor.name in entries:
                    first = entries[descriptor.name]
                    raise PluginError(
                        f"two plugins provide the {KIND_NAMES[kind]} {descriptor.name!r}: "
                        f"{first.plugin!r} ({first.distribution}) and {plugin!r} ({origin}); "
                        "uninstall or block one (--block NAME or VSURGERY_BLOCK_PLUGINS)"
                    )
                entries[descriptor.name] = Entry(descriptor, plugin, origin)
        return entries

    def _unknown_message(self, kind: type[Descriptor], name: str, known: list[str]) -> str:
        what = KIND_NAMES[kind]
        message = f"unknown {what} {name!r}"
        if known:
            close = difflib.get_close_matches(name, known, n=len(known), cutoff=0.0)
            ordered = close + [k for k in known if k not in close]
            best = difflib.get_close_matches(name, known, n=1, cutoff=0.6)
            hint = f"; did you mean {best[0]!r}?" if best else ";"
            message += f"{hint} known {what}s: {', '.join(ordered)}"
        else:
            message += f"; no {what}s are installed"
        if self.manager.failures:
            message += "; plugins that failed to import: " + "; ".join(
                str(f) for f in self.manager.failures
            )
        return message


def _hook_of(kind: type[Descriptor]) -> str:
    for hook, yields in HOOK_TYPES.items():
        if yields is kind:
            return hook
    raise TypeError(f"{kind.__name__} is not a plugin descriptor type")


def iter_all(registry: Registry) -> Iterable[tuple[str, type[Descriptor], Entry]]:
    """Yield (hook, kind, entry) for every descriptor, hook by hook as `HOOK_TYPES` orders
    them, names sorted within a kind."""
    for hook, kind in HOOK_TYPES.items():
        entries = registry.entries(kind)
        for name in sorted(entries):
            yield hook, kind, entries[name]
