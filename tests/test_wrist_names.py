"""Bone names: the spellings of segmentation exports map to the canonical names."""

import pytest
from vsurgery_wrist.names import BONE_NAMES, canonical_name


@pytest.mark.parametrize(
    ("spelling", "name"),
    [
        ("Lunate", "lunate"),
        ("lunate_R", "lunate"),
        ("triquetral", "triquetrum"),
        ("Os_Capitatum", "capitate"),
        ("os capitatum", "capitate"),
        ("navicular", "scaphoid"),
        ("greater-multangular", "trapezium"),
        ("MC3", "mc3"),
        ("mc_3", "mc3"),
        ("3mc", "mc3"),
        ("third_metacarpal", "mc3"),
        ("Metacarpal 5", "mc5"),
        ("first metacarpal left", "mc1"),
        ("metacarpal_II", "mc2"),
        ("distal_radius", "radius"),
        ("Ulna.R", "ulna"),
        ("hamate bone", "hamate"),
    ],
)
def test_synonyms_map_to_canonical_names(spelling, name):
    assert canonical_name(spelling) == name


@pytest.mark.parametrize("spelling", ["skin", "mc6", "metacarpal", "phalanx_2", "", "right"])
def test_non_bones_map_to_nothing(spelling):
    assert canonical_name(spelling) is None


def test_every_canonical_name_is_its_own_spelling():
    assert [canonical_name(n) for n in BONE_NAMES] == list(BONE_NAMES)
