"""Request bodies of ``POST /scenes``: JSON or a point cloud, raw or as a multipart file, or a depth image
with its camera's intrinsics (multipart: ``depth``, ``intrinsics``, optional ``colour`` and ``depth_scale``);
and the schema of the scene JSON, which the OpenAPI document shows and :mod:`kb.scene_format` checks.
"""

from __future__ import annotations

import json
import math
import tempfile
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from fastapi import Request
from qsn3d.kb.scene_format import SceneError, scene_json_schema

MAX_OBJECTS = 500
MAX_TIME = 1e11   # seconds since the epoch (the year 5138)
# The multipart parts of a depth image upload besides the image itself (``depth``, or the one file part).
DEPTH_PARTS = ("intrinsics", "colour", "color", "depth_scale")
NEEDS_INTRINSICS = ("a depth image needs its camera's intrinsics: send it as multipart/form-data with a 'depth' "
                    "part (a 16-bit PNG or PGM) and an 'intrinsics' part (JSON: width, height and fx, fy, cx, cy, "
                    "or Open3D's intrinsic_matrix)")


@dataclass(frozen=True)
class DepthUpload:
    """A depth image sent to ``POST /scenes`` with what back-projects it (:mod:`perception.capture`'s
    ``intrinsics`` and ``depth_scale`` options), and the colour image registered to it if one came."""

    data: bytes
    suffix: str                     # ".png" or ".pgm"
    intrinsics: Any                 # a perception.camera.CameraIntrinsics
    depth_scale: float | None
    colour: bytes | None


@dataclass(frozen=True)
class SceneBody:
    """What a client sent to ``POST /scenes``: the bytes, the file's name if it came as a file, and
    whether it is JSON (by its content type or its first byte) rather than a point cloud; ``depth`` for a
    depth image with its intrinsics."""

    data: bytes
    file_name: str | None
    is_json: bool
    depth: DepthUpload | None = None


def depth_suffix(data: bytes) -> str | None:
    """``.png`` or ``.pgm`` from a depth image's first bytes (PNG's signature, netpbm's P5 or P2); None for
    anything else."""
    if data.startswith(b"\x89PNG\r\n\x1a\n"):
        return ".png"
    if data[:2] in (b"P5", b"P2") and data[2:3].isspace():
        return ".pgm"
    return None


def parse_intrinsics(data: bytes) -> Any:
    """The :class:`perception.camera.CameraIntrinsics` of an ``intrinsics`` part: the JSON that ``qsn3d
    describe --intrinsics`` reads (:func:`perception.cloud_io.read_intrinsics`), with positive sizes and focal
    lengths and finite numbers; SceneError saying what is wrong otherwise."""
    from qsn3d.perception.cloud_io import read_intrinsics

    try:
        value = parse_json(data)
    except SceneError as error:
        raise SceneError(f"the intrinsics part is not JSON: {error}") from None
    if not isinstance(value, dict):
        raise SceneError("the intrinsics part must be a JSON object (width, height and fx, fy, cx, cy, or "
                         "Open3D's intrinsic_matrix)")
    missing = [key for key in ("width", "height") if key not in value]
    if "intrinsic_matrix" not in value:
        missing += [key for key in ("fx", "fy", "cx", "cy") if key not in value]
    if missing:
        raise SceneError(f"the intrinsics part lacks {', '.join(missing)} (width, height and fx, fy, cx, cy, or "
                         f"Open3D's intrinsic_matrix)")
    with tempfile.TemporaryDirectory(prefix="qsn3d-intrinsics-") as directory:
        path = Path(directory) / "intrinsics.json"
        path.write_bytes(data)
        try:
            intrinsics = read_intrinsics(path)
        except ValueError as error:
            raise SceneError(str(error).replace(f"{path}: ", "the intrinsics part is ")) from None
    numbers = (intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy)
    if not all(math.isfinite(v) for v in numbers) or intrinsics.fx <= 0 or intrinsics.fy <= 0:
        raise SceneError("the intrinsics part needs finite numbers, fx and fy positive")
    if intrinsics.width <= 0 or intrinsics.height <= 0:
        raise SceneError("the intrinsics part needs a positive width and height")
    scale = intrinsics.depth_scale
    if scale is not None and not (math.isfinite(scale) and scale > 0):
        raise SceneError("the intrinsics part's depth scale must be a positive number")
    return intrinsics


def parse_depth_scale(text: str) -> float:
    try:
        scale = float(text)
    except ValueError:
        raise SceneError(f"depth_scale {text[:40]!r} is not a number (depth units per metre, e.g. 1000)") from None
    if not (math.isfinite(scale) and scale > 0):
        raise SceneError("depth_scale must be a positive number (depth units per metre, e.g. 1000)")
    return scale


async def _part_bytes(value: Any) -> bytes:
    """A multipart part's bytes, a file or a text field."""
    return value.encode("utf-8") if isinstance(value, str) else await value.read()


async def _depth_upload(data: bytes, suffix: str | None, parts: dict[str, Any]) -> DepthUpload:
    if suffix is None:
        raise SceneError("the depth part is not a depth image (a 16-bit PNG or a PGM)")
    if "intrinsics" not in parts:
        raise SceneError(NEEDS_INTRINSICS)
    intrinsics = parse_intrinsics(await _part_bytes(parts["intrinsics"]))
    scale = parts.get("depth_scale")
    depth_scale = None if scale is None else parse_depth_scale(
        scale if isinstance(scale, str) else (await scale.read()).decode("utf-8", "replace"))
    colour_part = parts.get("colour", parts.get("color"))
    colour = None if colour_part is None else await _part_bytes(colour_part)
    if colour is not None and not colour.strip():
        raise SceneError("the colour part is empty")
    return DepthUpload(data, suffix, intrinsics, depth_scale, colour)


async def read_scene_body(request: Request) -> SceneBody:
    content_type = request.headers.get("content-type", "").split(";")[0].strip().lower()
    depth: DepthUpload | None = None
    if content_type == "multipart/form-data":
        try:
            form = await request.form()
        except Exception as error:  # malformed multipart: the client's mistake
            raise SceneError(f"malformed multipart body: {error}") from None
        try:
            parts = dict(form.multi_items())
            # The capture: a 'depth' part, else a 'file' part, else the first file part that is not one of a
            # depth image's companions.
            main = parts.get("depth", parts.get("file"))
            if main is None or isinstance(main, str):
                uploads = [value for key, value in form.multi_items()
                           if not isinstance(value, str) and key not in DEPTH_PARTS]
                main = uploads[0] if uploads else None
            if main is None:
                raise SceneError("the multipart body has no file part")
            data = await main.read()
            file_name = main.filename
            suffix = depth_suffix(data)
            if "depth" in parts or (suffix is not None and data.strip()):
                depth = await _depth_upload(data, suffix, parts)
            elif any(key in parts for key in DEPTH_PARTS):
                raise SceneError(f"{', '.join(k for k in DEPTH_PARTS if k in parts)}: only with a depth image (a "
                                 f"'depth' part, a 16-bit PNG or a PGM)")
        finally:
            await form.close()
    else:
        data = await request.body()
        file_name = None
        if depth_suffix(data) is not None:
            raise SceneError(NEEDS_INTRINSICS)
    if not data.strip():
        raise SceneError("the body is empty: send a scene JSON, a PCD/PLY point cloud or a depth image")
    return SceneBody(data, file_name, depth is None and (content_type.endswith("json")
                                                         or data.lstrip()[:1] in (b"{", b"[")), depth)


def _parse_int(text: str) -> int | float:
    # A huge integer becomes an (infinite) float that validation refuses, not an OverflowError.
    return int(text) if len(text) < 19 else float(text)


def parse_json(body: bytes) -> Any:
    """The JSON value of a request body; SceneError for anything that is not JSON."""
    try:
        value = json.loads(body, parse_int=_parse_int)
    except RecursionError:
        raise SceneError("the JSON is nested too deeply") from None
    except UnicodeDecodeError:
        raise SceneError("the body is not UTF-8 text") from None
    except ValueError as error:
        raise SceneError(f"invalid JSON: {error}") from None
    try:  # strings with lone surrogates cannot be stored or sent to Prolog
        json.dumps(value, ensure_ascii=False).encode("utf-8")
    except UnicodeEncodeError:
        raise SceneError("the JSON holds a string that is not valid Unicode") from None
    except RecursionError:
        raise SceneError("the JSON is nested too deeply") from None
    return value


def cloud_suffix(data: bytes) -> str | None:
    """``.ply`` or ``.pcd`` from a point cloud's first bytes; None for anything else."""
    head = data[:512].lstrip()
    if head.startswith(b"ply"):
        return ".ply"
    lines = head.splitlines()
    if head.startswith(b"# .PCD") or any(line.split(b" ", 1)[0] in (b"VERSION", b"FIELDS") for line in lines[:3]):
        return ".pcd"
    return None


def time_stamp(value: Any) -> float | None:
    """A scene's ``time`` (seconds since the epoch or an ISO 8601 date) as seconds; None if absent."""
    if value is None:
        return None
    if isinstance(value, bool):
        raise SceneError("time must be seconds since the epoch or an ISO 8601 date")
    if isinstance(value, int | float):
        if not math.isfinite(value) or not 0 <= value < MAX_TIME:
            raise SceneError(f"time must be seconds since the epoch (0 to {MAX_TIME:g})")
        return float(value)
    if isinstance(value, str):
        try:
            parsed = datetime.fromisoformat(value.replace("Z", "+00:00"))
        except ValueError:
            raise SceneError(f"time {value[:40]!r} is not an ISO 8601 date") from None
        if parsed.tzinfo is None:
            parsed = parsed.replace(tzinfo=UTC)
        return parsed.timestamp()
    raise SceneError("time must be seconds since the epoch or an ISO 8601 date")


def check_size(value: Any) -> None:
    """The service's own limits on a scene JSON, before :func:`kb.scene_format.validate_scene`."""
    if not isinstance(value, dict):
        raise SceneError("a scene must be a JSON object with 'objects'")
    if isinstance(value.get("objects"), list) and len(value["objects"]) > MAX_OBJECTS:
        raise SceneError(f"a scene may have at most {MAX_OBJECTS} objects")


def scene_body_schema(categories: list[str]) -> dict[str, Any]:
    """``SceneIn``: the scene format (kb.scene_format) with what the service adds to it: at most
    :data:`MAX_OBJECTS` objects, categories the knowledge base can name (its narratives need a noun
    for each), and ``time``."""
    schema = scene_json_schema()
    schema["title"] = "SceneIn"
    objects = schema["properties"]["objects"]
    objects["maxItems"] = MAX_OBJECTS
    objects["items"]["properties"]["category"] = {"type": "string", "enum": sorted(categories),
                                                  "description": "a category of the knowledge base (kb/categories.pl)"}
    schema["properties"]["time"] = {
        "anyOf": [{"type": "number", "minimum": 0, "exclusiveMaximum": MAX_TIME},
                  {"type": "string", "format": "date-time"}, {"type": "null"}],
        "description": "when it was perceived: seconds since the epoch or ISO 8601; default now"}
    return schema
