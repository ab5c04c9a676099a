#!/usr/bin/python3
"""The dem/ folders include only from their own layer and those below, in the order docs/design.md
states (its line "layers: ..."); a known wrong-way include would be listed in KNOWN (none is), and
the test fails when a new one appears or when a listed one has gone (so that the list stays true)."""
import pathlib
import re
import unittest

ROOT = pathlib.Path(__file__).resolve().parents[2]
KNOWN = set()  # (file, folder) pairs that include upwards, each explained in docs/design.md
INCLUDE = re.compile(r'^\s*#\s*include\s+"dem/([a-z_]+)/', re.M)


def layers():
    text = (ROOT / "docs" / "design.md").read_text(encoding="utf-8")
    m = re.search(r"^layers: (.+)$", text, re.M)
    if not m:
        raise AssertionError("docs/design.md has no line 'layers: ...'")
    return {folder: k for k, group in enumerate(m.group(1).split("|")) for folder in group.split()}


def wrong_way(order):
    found, unknown = set(), set()
    for f in sorted((ROOT / "dem").rglob("*")):
        if f.suffix not in (".hpp", ".cpp"):
            continue
        here = f.relative_to(ROOT / "dem").parts[0]
        if here not in order:
            unknown.add(here)
            continue
        for there in INCLUDE.findall(f.read_text(encoding="utf-8")):
            if there not in order:
                unknown.add(there)
            elif order[there] > order[here]:
                found.add((str(f.relative_to(ROOT)), there))
    return found, unknown


class Layers(unittest.TestCase):
    def test_every_folder_has_a_layer_and_includes_run_downwards(self):
        order = layers()
        found, unknown = wrong_way(order)
        self.assertEqual(unknown, set(), "dem folders missing from docs/design.md's layers line")
        self.assertEqual(found - KNOWN, set(), "includes from a higher layer (docs/design.md, Layers)")
        self.assertEqual(KNOWN - found, set(), "a listed wrong-way include has gone: take it off KNOWN")

    def test_the_check_finds_a_wrong_way_include(self):
        order = layers()
        order["contact"], order["sim"] = order["sim"], order["contact"]  # swapped: sim's includes of contact now point up
        found, _ = wrong_way(order)
        self.assertTrue(any(f.startswith("dem/sim/") and t == "contact" for f, t in found))


if __name__ == "__main__":
    unittest.main()
