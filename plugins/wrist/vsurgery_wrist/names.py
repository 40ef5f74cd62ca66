"""Name the bones of the wrist: canonical names, their groups, and the spellings users write.

Canonical names are lower case: ``radius, ulna, scaphoid, lunate, triquetrum, pisiform,
trapezium, trapezoid, capitate, hamate, mc1 .. mc5``. `canonical_name` maps the spellings
found in segmentation exports (``triquetral``, ``os_capitatum``, ``MC3``,
``third_metacarpal``, ``Lunate_R``) to them.
"""

from __future__ import annotations

import re

FOREARM: tuple[str, ...] = ("radius", "ulna")
PROXIMAL_ROW: tuple[str, ...] = ("scaphoid", "lunate", "triquetrum", "pisiform")
DISTAL_ROW: tuple[str, ...] = ("trapezium", "trapezoid", "capitate", "hamate")
CARPALS: tuple[str, ...] = PROXIMAL_ROW + DISTAL_ROW
METACARPALS: tuple[str, ...] = ("mc1", "mc2", "mc3", "mc4", "mc5")

#: Every canonical bone name, proximal to distal, radial to ulnar within a group.
BONE_NAMES: tuple[str, ...] = FOREARM + CARPALS + METACARPALS

#: Long bones: their long axis (radius, ulna) or primary axis (metacarpals) is a landmark.
LONG_BONES: tuple[str, ...] = FOREARM + METACARPALS

_ORDINALS = {
    "first": 1, "second": 2, "third": 3, "fourth": 4, "fifth": 5,
    "1st": 1, "2nd": 2, "3rd": 3, "4th": 4, "5th": 5,
    "i": 1, "ii": 2, "iii": 3, "iv": 4, "v": 5,
}  # fmt: skip

#: Other spellings of each bone (English, Latin, older names, adjectives), lower case.
SYNONYMS: dict[str, tuple[str, ...]] = {
    "radius": ("radial", "os_radius", "distal_radius"),
    "ulna": ("ulnar", "os_ulna", "distal_ulna"),
    "scaphoid": ("navicular", "os_scaphoideum", "scaphoideum", "os_naviculare"),
    "lunate": ("semilunar", "os_lunatum", "lunatum"),
    "triquetrum": ("triquetral", "os_triquetrum", "cuneiform", "triangular"),
    "pisiform": ("os_pisiforme", "pisiforme"),
    "trapezium": ("greater_multangular", "os_trapezium", "multangulum_majus"),
    "trapezoid": ("lesser_multangular", "os_trapezoideum", "trapezoideum", "multangulum_minus"),
    "capitate": ("os_capitatum", "capitatum", "magnum", "os_magnum"),
    "hamate": ("os_hamatum", "hamatum", "unciform"),
}

# Words that mark a side or a file's role, dropped before matching ("Lunate_R", "left_mc2").
_NOISE = {"r", "l", "right", "left", "bone", "seg", "mesh", "surface", "label", "os"}

_ALIASES: dict[str, str] = {
    spelling: name for name, spellings in SYNONYMS.items() for spelling in (name, *spellings)
}


def _metacarpal(words: list[str]) -> str | None:
    """Return ``mcN`` for ``mc3``, ``mc_3``, ``metacarpal3``, ``third_metacarpal``, ...."""
    joined = "".join(words)
    match = re.fullmatch(r"(?:mc|mcp|metacarpal|metacarpus|meta|os_metacarpale)([1-5])", joined)
    if match:
        return f"mc{match.group(1)}"
    match = re.fullmatch(r"([1-5])(?:mc|metacarpal|metacarpus)", joined)
    if match:
        return f"mc{match.group(1)}"
    ordinals = [_ORDINALS[w] for w in words if w in _ORDINALS]
    if len(ordinals) == 1 and any(w.startswith(("metacarp", "mc")) for w in words):
        return f"mc{ordinals[0]}"
    return None


def canonical_name(spelling: str) -> str | None:
    """Return the canonical bone name that `spelling` means, or None if it names no bone.

    Case, separators (space, ``-``, ``_``, ``.``), side marks (``_R``, ``left``) and filler
    words (``bone``, ``os``) are ignored.
    """
    words = [w for w in re.split(r"[\s\-_.]+", spelling.strip().lower()) if w]
    if not words:
        return None
    joined = "_".join(words)
    if joined in _ALIASES:
        return _ALIASES[joined]
    content = [w for w in words if w not in _NOISE]
    if not content:
        return None
    for candidate in ("_".join(content), "os_" + "_".join(content)):
        if candidate in _ALIASES:
            return _ALIASES[candidate]
    return _metacarpal(content)


def joint_kind(a: str, b: str) -> str:
    """Return the kind of joint between bones `a` and `b` (radiocarpal, ulnocarpal,
    radioulnar, midcarpal, intercarpal, carpometacarpal, intermetacarpal, or other)."""
    pair = {a, b}
    if pair == {"radius", "ulna"}:
        return "radioulnar"
    for forearm, kind in (("radius", "radiocarpal"), ("ulna", "ulnocarpal")):
        if forearm in pair and pair - {forearm} <= set(CARPALS):
            return kind
    if pair <= set(CARPALS):
        if len(pair & set(PROXIMAL_ROW)) == 1 and len(pair & set(DISTAL_ROW)) == 1:
            return "midcarpal"
        return "intercarpal"
    if pair <= set(METACARPALS):
        return "intermetacarpal"
    if len(pair & set(METACARPALS)) == 1 and len(pair & set(CARPALS)) == 1:
        return "carpometacarpal"
    return "other"
