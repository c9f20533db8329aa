"""Request bodies of ``POST /scenes``: JSON or a point cloud, raw or as a multipart file; and the
schema of the scene JSON, which the OpenAPI document shows and :mod:`kb.scene_format` checks.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

from fastapi import Request
from qsn3d.kb.scene_format import SceneError, scene_json_schema

MAX_OBJECTS = 500
MAX_TIME = 1e11   # seconds since the epoch (the year 5138)


@dataclass(frozen=True)
class SceneBody:
    """What a client sent to ``POST /scenes``: the bytes, the file's name if it came as a file, and
    whether it is JSON (by its content type or its first byte) rather than a point cloud."""

    data: bytes
    file_name: str | None
    is_json: bool


async def read_scene_body(request: Request) -> SceneBody:
    content_type = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if content_type == "multipart/form-data":
        try:
            form = await request.form()
        except Exception as error:  # malformed multipart: the client's mistake
            raise SceneError(f"malformed multipart body: {error}") from None
        uploads = [value for value in form.values() if not isinstance(value, str)]
        if not uploads:
            raise SceneError("the multipart body has no file part")
        data = await uploads[0].read()
        file_name = uploads[0].filename
        await form.close()
    else:
        data = await request.body()
        file_name = None
    if not data.strip():
        raise SceneError("the body is empty: send a scene JSON or a PCD/PLY point cloud")
    return SceneBody(data, file_name, content_type.endswith("json") or data.lstrip()[:1] in (b"{", b"["))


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
