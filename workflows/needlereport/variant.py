"""Scene variants: a base scene with values replaced at JSON pointers (RFC 6901, e.g.
/particles/0/aspect_ratio). Only existing paths may be set, so a typo is refused with its path, and
relative file paths in the scene (meshes, particle CSVs) are rewritten for the variant's folder."""
import copy
import json
import os

from .errors import InputError

FILE_KEYS = {("walls", "stl"), ("particles", "csv")}


def parse_assignment(text):
    """'/a/0/b=value' -> ('/a/0/b', value), value read as JSON (else taken as a string)."""
    if "=" not in text:
        raise ValueError(f"--set {text!r}: expected /json/pointer=value")
    path, raw = text.split("=", 1)
    try:
        return path, json.loads(raw)
    except json.JSONDecodeError:
        return path, raw


def _tokens(pointer):
    if not pointer.startswith("/"):
        raise ValueError(f"{pointer!r}: a JSON pointer starts with '/'")
    return [t.replace("~1", "/").replace("~0", "~") for t in pointer[1:].split("/")]


def _step(node, token, done, where, pointer):
    here = "/" + "/".join(done) if done else "(the top level)"
    if isinstance(node, dict):
        if token not in node:
            raise InputError(where, f"{pointer}: no key '{token}' at {here} (it has: {', '.join(sorted(node))})")
        return token
    if isinstance(node, list):
        if not token.isdigit() or int(token) >= len(node):
            raise InputError(where, f"{pointer}: no element {token} at {here} (it has {len(node)})")
        return int(token)
    raise InputError(where, f"{pointer}: {here} is a {type(node).__name__}, not an object or array")


def _is_number(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _same_kind(old, new, where, pointer):
    """A number does not become a string: '5.0e6' from a YAML file is one, and the scene would refuse
    it later. It may become an object (aspect_ratio takes a number or a distribution)."""
    if _is_number(old) and not _is_number(new) and not isinstance(new, dict):
        raise InputError(where, f"{pointer}: the base scene has the number {old} here, the override gives {new!r} "
                                f"({type(new).__name__}); in YAML write 5.0e+6, not 5.0e6")


def set_pointer(doc, pointer, value, where):
    """Replaces the value at an existing pointer; InputError naming the pointer otherwise."""
    toks = _tokens(pointer)
    node = doc
    for k, tok in enumerate(toks):
        key = _step(node, tok, toks[:k], where, pointer)
        if k == len(toks) - 1:
            _same_kind(node[key], value, where, pointer)
            node[key] = value
        else:
            node = node[key]
    return doc


def rebase_files(scene, base_dir, new_dir):
    """Relative mesh and CSV paths, as seen from the variant's folder."""
    for group, key in FILE_KEYS:
        for item in scene.get(group, []):
            if isinstance(item, dict) and isinstance(item.get(key), str) and not os.path.isabs(item[key]):
                target = os.path.normpath(os.path.join(base_dir, item[key]))
                item[key] = os.path.relpath(target, new_dir)
    return scene


def make_variant(base_path, assignments, out_path, description=None):
    try:
        with open(base_path, encoding="utf-8") as f:
            base = json.load(f)
    except FileNotFoundError:
        raise InputError(base_path, "no such file")
    except json.JSONDecodeError as e:
        raise InputError(base_path, f"not JSON ({e})")
    scene = copy.deepcopy(base)
    for pointer, value in assignments:
        set_pointer(scene, pointer, value, base_path)
    rebase_files(scene, os.path.dirname(os.path.abspath(base_path)), os.path.dirname(os.path.abspath(out_path)))
    if description is not None and "description" in scene:
        scene["description"] = description
    return scene
