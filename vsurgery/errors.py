"""Errors a user can cause, each saying what is wrong and where.

Every error a user can trigger (a bad file, a missing bone, an impossible placement, an
unknown plugin, a diverging solve) is a `VSurgeryError`. The CLI prints its message in one or
two lines and exits with status 2; anything else is a bug in vsurgery and keeps its traceback.
"""


class VSurgeryError(Exception):
    """Base of every error caused by the user's input, plugins or models."""


class InputError(VSurgeryError):
    """A file, parameter or option given by the user is unreadable or out of range.

    `key` is where the bad value sits in what the user gave: the path of table keys and
    list positions (0-based) to it, ``("steps", 1, "angle")``; empty when unknown. A reader
    of an input file turns it into the file's line (`vsurgery.schema.InputFile.error`).
    """

    def __init__(self, message: str, key: tuple[str | int, ...] = ()) -> None:
        super().__init__(message)
        self.key = tuple(key)


class PluginError(VSurgeryError):
    """A plugin failed to import, or two plugins claim one name."""


class UnknownNameError(VSurgeryError, KeyError):
    """A plugin name (implant, solver, step, ...) that no installed plugin provides."""

    def __str__(self) -> str:
        # KeyError's str() quotes its argument; a user message must read as a sentence.
        return str(self.args[0]) if self.args else ""


class AnatomyError(VSurgeryError):
    """The bones are unusable: open, overlapping, in the wrong units, or missing."""


class SurgeryError(VSurgeryError):
    """A surgical step cannot be performed as asked (impossible placement, overlap, ...)."""


class ModelError(VSurgeryError):
    """An FE model is inconsistent: a set names a missing node, a section lacks a material."""


class SolverError(VSurgeryError):
    """A solve failed: singular model, diverging increment, or a missing solver program."""
