"""The scene format: perceived objects as JSON, validated before they reach Prolog.

A scene is ``{"id": str, "objects": [object, ...], "params": {...}?, "name"?, "tags"?,
"rejected"?}``; an object is ``{"id": str, "category": str, "centre": [x, y, z], "size": [w, h, d],
"facing": [x, y, z] | null, "confidence": float?}`` in the observer's floor frame (metres,
x right, y down, z forward). ``facing`` is the object's front, a non-zero horizontal vector
normalised here; null for a non-oriented object. ``rejected`` (optional) lists what perception
set aside, no objects of the scene and no facts: ``{"centre", "size", "points", "reason"}`` of each
cluster (``describe``'s ``rejected``: "clutter", "unsure", "wall piece: ...", "implausible size for
officeChair: 3.76 m tall", ...).

The limits below are stated once: the validators check them and :func:`scene_json_schema`
documents them (the HTTP service's OpenAPI document takes its scene body from there).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

PARAMETERS = {
    "distance_threshold": "number",
    "distance_bounds": "numbers",
    "distance_labels": "labels",
    "location_angles": "numbers",
    "location_labels": "labels",
    "close_distance": "number",
    "location_vagueness": "number",
    "distance_vagueness": "number",
    "intrinsic_front_angle": "number",
    "intrinsic_back_angle": "number",
    "in_between_ratio": "number",
    "move_threshold": "number",
    "replace_distance": "number",
}
LABEL_PATTERN = r"^[a-z][A-Za-z0-9_]*$"
_LABEL = re.compile(LABEL_PATTERN)
MAX_TEXT = 200            # characters of an object's id or category, and of a scene's id
MAX_COORDINATE = 1e6      # metres: a room's coordinates and sizes, far inside Prolog's float range
MIN_FACING = 1e-9         # a facing whose x and z are both smaller than this has no direction
MAX_REASON = 500          # characters of the reason a cluster was set aside
MAX_POINTS = 10**9        # points in a cluster set aside

class SceneError(ValueError):
    """A scene or a parameter that is not in the documented format."""


def _finite(value: Any) -> float | None:
    """``value`` as a finite float, or None (booleans, non-numbers, NaN, infinities, huge integers)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    try:
        number = float(value)
    except OverflowError:
        return None
    return number if math.isfinite(number) else None


def _vector(value: Any, where: str) -> list[float]:
    if not isinstance(value, list) or len(value) != 3:
        raise SceneError(f"{where} must be a list of 3 numbers, got {json.dumps(value)[:60]}")
    numbers = []
    for item in value:
        if isinstance(item, bool) or not isinstance(item, int | float):
            raise SceneError(f"{where} must hold numbers, got {json.dumps(item)[:40]}")
        number = _finite(item)
        if number is None:
            raise SceneError(f"{where} must hold finite numbers, got {str(item)[:40]}")
        if abs(number) > MAX_COORDINATE:
            raise SceneError(f"{where} must hold numbers from -{MAX_COORDINATE:g} to {MAX_COORDINATE:g}, "
                             f"got {str(item)[:40]}")
        numbers.append(number)
    return numbers


# A character that is white space neither to Python (str.isspace: also \x1c-\x1f, \x85) nor to the
# ECMA-262 regular expressions of JSON Schema (also \ufeff): text is blank alike to both.
NOT_BLANK = r"[^\s\x1c-\x1f\x85\ufeff]"


def _text(value: Any, where: str) -> str:
    if not isinstance(value, str) or not re.search(NOT_BLANK, value):
        raise SceneError(f"{where} must be a non-empty string")
    if len(value) > MAX_TEXT:
        raise SceneError(f"{where} is longer than {MAX_TEXT} characters")
    return value


def validate_object(obj: Any, index: int) -> dict[str, Any]:
    """A validated copy of one perceived object (facing normalised to a unit vector)."""
    where = f"objects[{index}]"
    if not isinstance(obj, dict):
        raise SceneError(f"{where} must be an object")
    for key in ("id", "category", "centre", "size"):
        if key not in obj:
            raise SceneError(f"{where} has no {key!r}")
    out: dict[str, Any] = {
        "id": _text(obj["id"], f"{where}.id"),
        "category": _text(obj["category"], f"{where}.category"),
        "centre": _vector(obj["centre"], f"{where}.centre"),
        "size": _vector(obj["size"], f"{where}.size"),
    }
    if any(s < 0 for s in out["size"]):
        raise SceneError(f"{where}.size must not be negative")
    facing = obj.get("facing")
    if facing is None:
        out["facing"] = None
    else:
        fx, fy, fz = _vector(facing, f"{where}.facing")
        if max(abs(fx), abs(fz)) < MIN_FACING:
            raise SceneError(f"{where}.facing must have a non-zero horizontal direction (x, z)")
        length = math.sqrt(fx * fx + fz * fz)
        out["facing"] = [fx / length, 0.0, fz / length]
    if "confidence" in obj and obj["confidence"] is not None:
        confidence = obj["confidence"]
        number = _finite(confidence)
        if number is None or not 0.0 <= number <= 1.0:
            raise SceneError(f"{where}.confidence must be a number in [0, 1]")
        out["confidence"] = number
    return out


def validate_rejected(rejected: Any) -> list[dict[str, Any]]:
    """A validated copy of a scene's ``rejected`` clusters (None: none)."""
    if rejected is None:
        return []
    if not isinstance(rejected, list):
        raise SceneError("rejected must be a list of {centre, size, points, reason}")
    out = []
    for index, cluster in enumerate(rejected):
        where = f"rejected[{index}]"
        if not isinstance(cluster, dict):
            raise SceneError(f"{where} must be an object")
        for key in ("centre", "size", "reason"):
            if key not in cluster:
                raise SceneError(f"{where} has no {key!r}")
        entry: dict[str, Any] = {"centre": _vector(cluster["centre"], f"{where}.centre"),
                                 "size": _vector(cluster["size"], f"{where}.size")}
        if any(s < 0 for s in entry["size"]):
            raise SceneError(f"{where}.size must not be negative")
        points = cluster.get("points")
        if points is not None:
            number = _finite(points)  # JSON Schema's integer: 5 or 5.0
            if number is None or not number.is_integer() or not 0 <= number <= MAX_POINTS:
                raise SceneError(f"{where}.points must be a whole number from 0 to {MAX_POINTS}")
            entry["points"] = int(number)
        reason = cluster["reason"]
        if not isinstance(reason, str) or not re.search(NOT_BLANK, reason) or len(reason) > MAX_REASON:
            raise SceneError(f"{where}.reason must be a non-empty string of at most {MAX_REASON} characters")
        entry["reason"] = reason
        out.append(entry)
    return out


def validate_params(params: Any) -> dict[str, Any]:
    """A validated copy of knowledge-base parameter overrides (names as in kb/params.pl)."""
    if params is None:
        return {}
    if not isinstance(params, dict):
        raise SceneError("params must be an object of NAME: VALUE")
    out: dict[str, Any] = {}
    for name, value in params.items():
        kind = PARAMETERS.get(name)
        if kind is None:
            known = ", ".join(sorted(PARAMETERS))
            raise SceneError(f"unknown parameter {name!r} (known: {known})")
        if kind == "number":
            number = _finite(value)
            if number is None:
                raise SceneError(f"parameter {name} must be a finite number")
            if number < 0 or (number == 0 and not name.endswith("vagueness")):
                raise SceneError(f"parameter {name} must be positive")
            out[name] = number
        elif kind == "numbers":
            if not isinstance(value, list) or not all(_finite(v) is not None for v in value):
                raise SceneError(f"parameter {name} must be a list of finite numbers")
            if any(b <= a for a, b in zip(value, value[1:], strict=False)):
                raise SceneError(f"parameter {name} must be increasing")
            out[name] = [float(v) for v in value]
        else:
            if not isinstance(value, list) or not value or not all(
                isinstance(v, str) and _LABEL.match(v) for v in value
            ):
                raise SceneError(f"parameter {name} must be a list of lower-case label names")
            if len(set(value)) != len(value):
                raise SceneError(f"parameter {name} has a repeated label")
            out[name] = list(value)
    return out


def parse_param_assignment(text: str) -> tuple[str, Any]:
    """``NAME=VALUE`` from the command line; lists are comma-separated."""
    if "=" not in text:
        raise SceneError(f"--set expects NAME=VALUE, got {text!r}")
    name, _, raw = text.partition("=")
    name = name.strip()
    kind = PARAMETERS.get(name)
    if kind is None:
        known = ", ".join(sorted(PARAMETERS))
        raise SceneError(f"unknown parameter {name!r} (known: {known})")
    raw = raw.strip()
    try:
        if kind == "number":
            value: Any = float(raw)
        elif kind == "numbers":
            value = [float(v) for v in raw.split(",") if v.strip()]
        else:
            value = [v.strip() for v in raw.split(",") if v.strip()]
    except ValueError:
        raise SceneError(f"parameter {name} needs {'a number' if kind == 'number' else 'numbers'}, "
                         f"got {raw!r}") from None
    validate_params({name: value})
    return name, value


def validate_scene(scene: Any) -> dict[str, Any]:
    """A validated, normalised copy of a scene; raises :class:`SceneError` on bad input."""
    if not isinstance(scene, dict):
        raise SceneError("a scene must be a JSON object with 'objects'")
    if "objects" not in scene:
        raise SceneError("the scene has no 'objects'")
    if not isinstance(scene["objects"], list):
        raise SceneError("'objects' must be a list")
    objects = [validate_object(obj, i) for i, obj in enumerate(scene["objects"])]
    seen: set[str] = set()
    for obj in objects:
        if obj["id"] in seen:
            raise SceneError(f"duplicate object id {obj['id']!r}")
        seen.add(obj["id"])
    out: dict[str, Any] = {"id": _text(scene.get("id", "scene"), "id"), "objects": objects}
    params = validate_params(scene.get("params"))
    if params:
        out["params"] = params
    for key in ("name", "source"):
        if isinstance(scene.get(key), str):
            out[key] = scene[key]
    rejected = validate_rejected(scene.get("rejected"))
    if rejected:
        out["rejected"] = rejected
    if "tags" in scene:
        tags = scene["tags"]
        if not isinstance(tags, list) or not all(isinstance(t, str) for t in tags):
            raise SceneError("tags must be a list of strings")
        out["tags"] = list(tags)
    return out


# -- the same format as a JSON Schema (2020-12, as OpenAPI 3.1 uses) ---------------------------

TEXT_SCHEMA = {"type": "string", "minLength": 1, "maxLength": MAX_TEXT, "pattern": NOT_BLANK,
               "description": f"not blank, at most {MAX_TEXT} characters"}


def _vector_schema(minimum: float, description: str) -> dict[str, Any]:
    return {"type": "array", "minItems": 3, "maxItems": 3, "description": description,
            "items": {"type": "number", "minimum": minimum, "maximum": MAX_COORDINATE}}


_HORIZONTAL = {"anyOf": [{"maximum": -MIN_FACING}, {"minimum": MIN_FACING}]}
_PARAMETER_SCHEMAS = {
    "number": {"type": "number", "exclusiveMinimum": 0},
    "numbers": {"type": "array", "items": {"type": "number"}, "description": "increasing"},
    "labels": {"type": "array", "minItems": 1, "uniqueItems": True,
               "items": {"type": "string", "pattern": LABEL_PATTERN}},
}


def _parameter_schema(name: str) -> dict[str, Any]:
    if name.endswith("vagueness"):  # a vague boundary may have no width
        return {"type": "number", "minimum": 0}
    return dict(_PARAMETER_SCHEMAS[PARAMETERS[name]])


def object_json_schema() -> dict[str, Any]:
    """One perceived object, as :func:`validate_object` takes it."""
    return {
        "type": "object",
        "description": "one perceived object, in the observer's floor frame (metres; x right, y down, z forward)",
        "required": ["id", "category", "centre", "size"],
        "properties": {
            "id": TEXT_SCHEMA,
            "category": TEXT_SCHEMA | {"examples": ["armChair"]},
            "centre": _vector_schema(-MAX_COORDINATE, "x, y, z") | {"examples": [[-1.1, 0.55, 3.2]]},
            "size": _vector_schema(0, "width (x), height (y), depth (z)"),
            "facing": {"anyOf": [
                {"allOf": [_vector_schema(-MAX_COORDINATE, "x, y, z"),
                           {"anyOf": [{"prefixItems": [_HORIZONTAL]}, {"prefixItems": [{}, {}, _HORIZONTAL]}]}]},
                {"type": "null"}],
                "description": "the object's front as a vector with a horizontal direction (x or z at least "
                               f"{MIN_FACING:g}); null if not oriented"},
            "confidence": {"anyOf": [{"type": "number", "minimum": 0, "maximum": 1}, {"type": "null"}]},
        },
    }


def rejected_json_schema() -> dict[str, Any]:
    """One cluster perception set aside, as :func:`validate_rejected` takes it."""
    return {
        "type": "object",
        "description": "a cluster that is no object of the scene, and why (observer's floor frame, metres)",
        "required": ["centre", "size", "reason"],
        "properties": {
            "centre": _vector_schema(-MAX_COORDINATE, "x, y, z"),
            "size": _vector_schema(0, "width (x), height (y), depth (z)"),
            "points": {"anyOf": [{"type": "integer", "minimum": 0, "maximum": MAX_POINTS}, {"type": "null"}]},
            "reason": {"type": "string", "minLength": 1, "maxLength": MAX_REASON, "pattern": NOT_BLANK,
                       "examples": ["clutter", "unsure", "wall piece: 0.04 m thin, 1.63 m tall or wide",
                                    "implausible size for officeChair: 3.76 m tall"]},
        },
    }


def scene_json_schema() -> dict[str, Any]:
    """A scene, as :func:`validate_scene` takes it. Two rules are beyond JSON Schema and said in the
    descriptions: object ids are unique within a scene, and a parameter's numbers are increasing."""
    return {
        "type": "object",
        "description": "a scene: its perceived objects and parameter overrides (object ids unique)",
        "required": ["objects"],
        "properties": {
            "id": TEXT_SCHEMA | {"description": "the scene's name for itself"},
            "name": {"description": "a display name; a value that is not a string is ignored"},
            "tags": {"type": "array", "items": {"type": "string"}},
            "params": {"anyOf": [{"type": "object", "additionalProperties": False,
                                  "properties": {name: _parameter_schema(name) for name in PARAMETERS}},
                                 {"type": "null"}],
                       "description": "parameter overrides, names as in kb/params.pl"},
            "objects": {"type": "array", "items": object_json_schema(),
                        "description": "the perceived objects; no two with the same id"},
            "rejected": {"anyOf": [{"type": "array", "items": rejected_json_schema()}, {"type": "null"}],
                         "description": "the clusters perception set aside (no objects, no facts), each "
                                        "with the reason"},
        },
    }


def load_scene(path: str | Path) -> dict[str, Any]:
    """Read and validate a scene JSON file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SceneError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise SceneError(f"{path}: is a directory, not a scene file") from None
    except UnicodeDecodeError:
        raise SceneError(f"{path}: not a UTF-8 text file") from None
    if not text.strip():
        raise SceneError(f"{path}: empty file")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise SceneError(f"{path}: invalid JSON ({error.msg} at line {error.lineno})") from None
    try:
        return validate_scene(data)
    except SceneError as error:
        raise SceneError(f"{path}: {error}") from None
