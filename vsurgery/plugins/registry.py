"""Look up plugin descriptors by name: ``registry.implant("dorsal-spider")``.

The registry calls each registration hook once, on first use, plugin by plugin, so that it
knows which plugin and distribution yielded each descriptor. Two descriptors of one kind with
one name are an error naming both distributions; an unknown name is an error listing the
known names, closest match first, and the plugins that failed to import.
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
    LigamentModel,
    LigamentSet,
    LoadCase,
    MaterialModel,
    Reporter,
    Solver,
    SurgicalStep,
)

D = TypeVar("D", bound=Descriptor)

#: What each descriptor type is called in messages.
KIND_NAMES: dict[type[Descriptor], str] = {
    Importer: "importer",
    ImplantFamily: "implant",
    LigamentModel: "ligament model",
    LigamentSet: "ligament set",
    LoadCase: "load case",
    MaterialModel: "material model",
    SurgicalStep: "surgical step",
    Solver: "solver",
    Reporter: "reporter",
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

    def entries(self, kind: type[Descriptor]) -> dict[str, Entry]:
        """Return every descriptor of `kind` with its origin, keyed by name."""
        if kind not in self._entries:
            hook = _hook_of(kind)
            for found_kind, entries in self._collect(hook).items():
                self._entries[found_kind] = entries
        return self._entries[kind]

    def _collect(self, hook: str) -> dict[type[Descriptor], dict[str, Entry]]:
        kinds = HOOK_TYPES[hook]
        found: dict[type[Descriptor], dict[str, Entry]] = {kind: {} for kind in kinds}
        caller = getattr(self.manager.hook, hook)
        # pluggy lists implementations last-registered first; built-ins come first here.
        for impl in reversed(caller.get_hookimpls()):
            origin = self.manager.distribution_of(impl.plugin_name)
            where = f"plugin {impl.plugin_name!r} ({origin})"
            try:
                yielded = list(impl.function() or ())
            except Exception as exc:  # a plugin's bug: say whose
                raise PluginError(
                    f"{where} failed in {hook}: {type(exc).__name__}: {exc}"
                ) from exc
            for descriptor in yielded:
                if not isinstance(descriptor, kinds):
                    expected = " or ".join(k.__name__ for k in kinds)
                    raise PluginError(
                        f"{where} yielded {type(descriptor).__name__} from {hook}; "
                        f"expected {expected}"
                    )
                entries = found[type(descriptor)]
                if descriptor.name in entries:
                    first = entries[descriptor.name]
                    raise PluginError(
                        f"two plugins provide the {KIND_NAMES[type(descriptor)]} "
                        f"{descriptor.name!r}: {first.plugin!r} ({first.distribution}) and "
                        f"{impl.plugin_name!r} ({origin}); uninstall or block one "
                        f"(--block NAME or VSURGERY_BLOCK_PLUGINS)"
                    )
                entries[descriptor.name] = Entry(descriptor, impl.plugin_name, origin)
        return {kind: dict(sorted(entries.items())) for kind, entries in found.items()}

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
    for hook, kinds in HOOK_TYPES.items():
        if kind in kinds:
            return hook
    raise TypeError(f"{kind.__name__} is not a plugin descriptor type")


def iter_all(registry: Registry) -> Iterable[tuple[str, type[Descriptor], Entry]]:
    """Yield (hook, kind, entry) for every descriptor, hook by hook as `HOOK_TYPES` orders
    them, names sorted within a kind."""
    for hook, kinds in HOOK_TYPES.items():
        for kind in kinds:
            for entry in registry.entries(kind).values():
                yield hook, kind, entry
