"""The HTTP service: stored scenes, their facts and narratives, questions, goals and diffs.

Routes are thin; :class:`SceneService` below does the work with the store (server/store.py) and
the knowledge base (kb/).  Derived results are pure functions of a stored scene (and the
request's options), and stored scenes never change, so they are cached per scene.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib
import importlib.util
import json
import math
import os
import sys
import tempfile
import threading
from collections import OrderedDict
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path
from typing import Annotated, Any, Literal

from fastapi import FastAPI, Query, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse, PlainTextResponse, Response
from fastapi.staticfiles import StaticFiles
from qsn3d.kb import api, query
from qsn3d.kb.scene_format import SceneError, validate_scene
from qsn3d.server.facts_cli import prolog_text
from qsn3d.server.schemas import (
    Answer,
    AskRequest,
    Deleted,
    Description,
    DiffOut,
    ErrorBody,
    Health,
    Narratives,
    QueryAnswer,
    Saliency,
    SceneCreated,
    SceneIn,
    SceneList,
    SceneSummary,
    StoredSceneOut,
    Style,
)
from qsn3d.server.store import SceneStore, StoredScene, StoreError

DEFAULT_MAX_BODY = 64 * 1024 * 1024
MAX_OBJECTS = 500
STATIC = Path(__file__).resolve().parent / "static"   # the web page (index.html, app.js, style.css)

View = Literal["top", "camera", "both"]
PictureFormat = Literal["png", "svg"]
MEDIA_TYPES = {"png": "image/png", "svg": "image/svg+xml"}
PICTURE_CACHE_SIZE = 256  # pictures are 50-300 kB each: far fewer than the facts and narratives


class NotFound(LookupError):
    """An unknown scene id (404)."""


class Unavailable(RuntimeError):
    """A part of qsn3d that this installation does not have (501)."""


class _Optional:
    """``module.attribute``, a part written by others that may not exist yet; imported on first use
    (perception pulls in Open3D and scikit-learn, which the rest of the service never needs)."""

    def __init__(self, module: str, attribute: str) -> None:
        self.module, self.attribute = module, attribute
        try:
            self.present = importlib.util.find_spec(module) is not None
        except (ImportError, ValueError):
            self.present = False
        self._function: Callable[..., Any] | None = None

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        if self._function is None:
            function = getattr(importlib.import_module(self.module), self.attribute, None)
            if function is None:
                raise Unavailable(f"{self.module}.{self.attribute} is missing in this installation")
            self._function = function
        return self._function(*args, **kwargs)


def _optional(module: str, attribute: str) -> _Optional | None:
    part = _Optional(module, attribute)
    return part if part.present else None


def _iso(time_stamp: float) -> str:
    return datetime.fromtimestamp(time_stamp, UTC).isoformat(timespec="milliseconds").replace("+00:00", "Z")


def _time_stamp(value: Any) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool):
        raise SceneError("time must be seconds since the epoch or an ISO 8601 date")
    if isinstance(value, int | float):
        if not math.isfinite(value) or not 0 <= value < 1e11:
            raise SceneError("time must be seconds since the epoch (0 to 1e11)")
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


class _LRU:
    def __init__(self, size: int) -> None:
        self.size = size
        self._items: OrderedDict[Any, Any] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, key: Any) -> Any:
        with self._lock:
            value = self._items.get(key)
            if value is not None:
                self._items.move_to_end(key)
            return value

    def put(self, key: Any, value: Any) -> None:
        with self._lock:
            self._items[key] = value
            self._items.move_to_end(key)
            while len(self._items) > self.size:
                self._items.popitem(last=False)

    def drop(self, predicate: Callable[[Any], bool]) -> None:
        with self._lock:
            for key in [key for key in self._items if predicate(key)]:
                del self._items[key]


class SceneService:
    """Stored scenes and what the knowledge base derives from them."""

    def __init__(self, store: SceneStore, cache_size: int = 8192, query_limits: query.QueryLimits | None = None
                 ) -> None:
        self.store = store
        self.query_limits = query_limits or query.QueryLimits()
        self._facts = _LRU(cache_size)
        self._narratives = _LRU(cache_size)
        self._diffs = _LRU(cache_size)
        self._pictures = _LRU(min(cache_size, PICTURE_CACHE_SIZE))
        # matplotlib's rc settings, which render_scene sets while it saves, are process-global.
        self._render_lock = threading.Lock()
        self._narrate = _optional("qsn3d.kb.narrative", "narratives")
        self._diff = _optional("qsn3d.kb.reasoning", "diff")
        self._ask = _optional("qsn3d.kb.reasoning", "ask")
        self._perceive = _optional("qsn3d.server.capture", "perceive_file")

    def available(self) -> dict[str, bool]:
        return {"narrative": self._narrate is not None, "reasoning": self._ask is not None,
                "perception": self._perceive is not None}

    # -- scenes ------------------------------------------------------------------------------

    def scene(self, identifier: str) -> StoredScene:
        stored = self.store.get(identifier)
        if stored is None:
            raise NotFound(f"no stored scene {identifier[:40]!r}")
        return stored

    def latest(self) -> StoredScene:
        stored = self.store.latest()
        if stored is None:
            raise NotFound("there are no stored scenes")
        return stored

    def add_json(self, value: Any) -> SceneCreated:
        if not isinstance(value, dict):
            raise SceneError("a scene must be a JSON object with 'objects'")
        if isinstance(value.get("objects"), list) and len(value["objects"]) > MAX_OBJECTS:
            raise SceneError(f"a scene may have at most {MAX_OBJECTS} objects")
        checked = validate_scene(value)
        if "name" not in checked and "id" in value:
            checked["name"] = checked["id"]          # the client's id becomes the name
        stamp = _time_stamp(value.get("time"))
        # Derive before storing: a scene the knowledge base cannot take is refused, not stored.
        facts = api.fact_clauses(checked)
        narratives = self._narratives_of(checked, "both", "paper")
        try:
            stored = self.store.add(checked, stamp)
        except StoreError as error:
            raise SceneError(str(error)) from None
        self._facts.put(stored.id, facts)
        self._narratives.put((stored.id, "both", "paper"), narratives)
        return SceneCreated(id=stored.id, objects=stored.objects, facts=facts, narratives=narratives)

    def add_cloud(self, data: bytes, suffix: str, file_name: str | None = None) -> SceneCreated:
        """Store the scene perceived in a point cloud, named after its file when it came as one."""
        if self._perceive is None:
            raise Unavailable("perception is unavailable in this installation (no server.capture."
                              "perceive_file); POST a scene JSON instead")
        with tempfile.TemporaryDirectory(prefix="qsn3d-upload-") as directory:
            path = Path(directory) / f"upload{suffix}"
            path.write_bytes(data)
            try:
                scene = self._perceive(str(path))
            except (ValueError, OSError) as error:
                raise SceneError(f"the point cloud could not be perceived: {error}") from None
        name = Path(file_name).stem[:200] if file_name else ""
        if name and isinstance(scene, dict) and "name" not in scene:
            scene["name"] = name
        return self.add_json(scene)

    def delete(self, identifier: str) -> None:
        if not self.store.delete(identifier):
            raise NotFound(f"no stored scene {identifier[:40]!r}")
        for cache in (self._facts, self._narratives, self._pictures):
            cache.drop(lambda key: key == identifier or (isinstance(key, tuple) and key[0] == identifier))
        self._diffs.drop(lambda key: identifier in key)

    def summaries(self, tag: str | None, offset: int, limit: int) -> SceneList:
        scenes = [s for s in self.store.all() if tag is None or tag in s.tags]
        page = scenes[offset:offset + limit]
        return SceneList(count=len(scenes), scenes=[
            SceneSummary(id=s.id, name=s.name, tags=s.tags, time=_iso(s.time), objects=len(s.objects)) for s in page])

    def stored(self, identifier: str) -> StoredSceneOut:
        s = self.scene(identifier)
        return StoredSceneOut(id=s.id, name=s.name, tags=s.tags, time=_iso(s.time), params=s.params,
                              objects=s.objects)

    # -- derived, cached ---------------------------------------------------------------------

    def facts(self, identifier: str) -> list[str]:
        cached = self._facts.get(identifier)
        if cached is None:
            cached = api.fact_clauses(self.scene(identifier).scene)
            self._facts.put(identifier, cached)
        return cached

    def facts_text(self, identifier: str) -> str:
        return prolog_text(f"qualitative facts of scene {identifier} (QSn3D, Table 1)", self.facts(identifier))

    def cached_narratives(self, identifier: str, saliency: str, style: str) -> Narratives | None:
        return self._narratives.get((identifier, saliency, style))

    def narratives(self, identifier: str, saliency: str, style: str) -> Narratives:
        key = (identifier, saliency, style)
        cached = self._narratives.get(key)
        if cached is None:
            cached = self._narratives_of(self.scene(identifier).scene, saliency, style)
            self._narratives.put(key, cached)
        return cached

    def _narratives_of(self, scene: dict[str, Any], saliency: str, style: str) -> Narratives:
        if self._narrate is None:
            return Narratives(A="" if saliency != "proximity" else None, B="" if saliency != "size" else None)
        texts = self._narrate(scene, saliency=saliency, style=style)
        return Narratives(A=texts.get("A"), B=texts.get("B"))

    def cached_picture(self, identifier: str, view: str, picture_format: str) -> bytes | None:
        return self._pictures.get((identifier, view, picture_format))

    def picture(self, identifier: str, view: str, picture_format: str) -> bytes:
        """The picture of a stored scene (server/render.py). No point cloud is stored, so the camera
        view draws each object's box projected into the image."""
        key = (identifier, view, picture_format)
        cached = self._pictures.get(key)
        if cached is None:
            stored = self.scene(identifier)
            from qsn3d.server.render import render_scene  # matplotlib: only when a picture is asked for

            with self._render_lock, tempfile.TemporaryDirectory(prefix="qsn3d-picture-") as directory:
                path = render_scene(stored.scene, Path(directory) / f"picture.{picture_format}", view=view)
                cached = path.read_bytes()
            self._pictures.put(key, cached)
        return cached

    # -- questions, goals, diffs -------------------------------------------------------------

    def _target(self, identifier: str | None) -> StoredScene:
        return self.latest() if identifier is None else self.scene(identifier)

    def ask(self, request: AskRequest) -> Answer | QueryAnswer:
        target = self._target(request.scene)
        if request.query is not None:
            return QueryAnswer(**query.run_query(request.query, target.scene, self.query_limits))
        if self._ask is None:
            raise Unavailable("English questions are unavailable in this installation (no kb.reasoning.ask)")
        scenes = {s.id: s.scene for s in self.store.all()}
        result = self._ask(request.question, target.scene, scenes=scenes)
        return Answer(answer=result["answer"], facts=list(result.get("facts", [])))

    def diff(self, before: str, after: str) -> DiffOut:
        key = (before, after)
        cached = self._diffs.get(key)
        if cached is None:
            first, second = self.scene(before), self.scene(after)
            if self._diff is None:
                raise Unavailable("scene diffs are unavailable in this installation (no kb.reasoning.diff)")
            result = self._diff(first.scene, second.scene)
            cached = DiffOut(changes=list(result["changes"]), plan=list(result["plan"]), text=result["text"])
            self._diffs.put(key, cached)
        return cached


class BodyLimit:
    """ASGI middleware: a request body over ``limit`` bytes is answered 413, whether it says its
    length (Content-Length) or streams it (chunked)."""

    def __init__(self, app: Any, limit: int) -> None:
        self.app = app
        self.limit = limit

    async def __call__(self, scope: dict[str, Any], receive: Callable[..., Any], send: Callable[..., Any]) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        for name, value in scope.get("headers", []):
            if name == b"content-length":
                try:
                    too_large = int(value) > self.limit
                except ValueError:
                    too_large = False
                if too_large:
                    await self._refuse(send)
                    return
        chunks: list[bytes] = []
        size = 0
        more = True
        while more:
            message = await receive()
            if message["type"] != "http.request":
                break
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > self.limit:
                await self._refuse(send)
                return
            chunks.append(chunk)
            more = message.get("more_body", False)
        body = b"".join(chunks)
        replayed = False

        async def replay() -> dict[str, Any]:
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)

    async def _refuse(self, send: Callable[..., Any]) -> None:
        payload = json.dumps({"detail": f"the request body is larger than {self.limit} bytes"}).encode()
        await send({"type": "http.response.start", "status": 413,
                    "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(payload)).encode()),
                                (b"connection", b"close")]})
        await send({"type": "http.response.body", "body": payload})


_ERRORS = {404: {"model": ErrorBody, "description": "unknown scene"},
           422: {"model": ErrorBody, "description": "invalid input"}}

_SCENE_BODY = {
    "requestBody": {
        "required": True,
        "description": "a scene JSON, or a point cloud (PCD or PLY) as the raw body or as a multipart file",
        "content": {
            "application/json": {"schema": {"$ref": "#/components/schemas/SceneIn"}},
            "application/octet-stream": {"schema": {"type": "string", "format": "binary"}},
            "multipart/form-data": {"schema": {"type": "object", "properties": {
                "file": {"type": "string", "format": "binary"}}}},
        },
    }
}


def create_app(data_dir: str | os.PathLike[str], max_body: int = DEFAULT_MAX_BODY,
               query_limits: query.QueryLimits | None = None) -> FastAPI:
    """The service over the store in ``data_dir``, refusing bodies over ``max_body`` bytes."""
    store = SceneStore.open(data_dir)
    report = store.report
    print(f"qsn3d: {report.loaded} stored scenes loaded from {store.path} in {report.seconds:.2f} s",
          file=sys.stderr, flush=True)
    for line in report.dropped:
        print(f"qsn3d: dropped at start-up: {line}", file=sys.stderr, flush=True)
    service = SceneService(store, query_limits=query_limits)

    @contextlib.asynccontextmanager
    async def lifespan(_: FastAPI) -> Any:
        yield
        store.close()

    app = FastAPI(title="qsn3d", version="0.1.0", lifespan=lifespan,
                  description="Qualitative spatial descriptors of 3D indoor scenes (QSn3D): stored scenes, "
                              "their Prolog facts and English narratives, questions, goals and diffs.")
    app.state.service = service
    app.add_middleware(BodyLimit, limit=max_body)

    @app.exception_handler(RequestValidationError)
    async def _bad_request(_: Request, error: RequestValidationError) -> JSONResponse:
        # FastAPI's own handler echoes the input, which may not be valid JSON (e.g. Infinity).
        detail = [{"loc": [str(part) for part in e.get("loc", ())], "msg": str(e.get("msg", "")),
                   "type": str(e.get("type", ""))} for e in error.errors()]
        return JSONResponse({"detail": detail}, status_code=422)

    @app.exception_handler(NotFound)
    async def _not_found(_: Request, error: NotFound) -> JSONResponse:
        return JSONResponse({"detail": str(error)}, status_code=404)

    @app.exception_handler(SceneError)
    async def _invalid(_: Request, error: SceneError) -> JSONResponse:
        return JSONResponse({"detail": str(error)}, status_code=422)

    @app.exception_handler(ValueError)
    async def _value(_: Request, error: ValueError) -> JSONResponse:
        # The knowledge base and perception raise ValueError (and subclasses) for input they refuse.
        return JSONResponse({"detail": str(error) or type(error).__name__}, status_code=422)

    @app.exception_handler(query.QueryError)
    async def _refused(_: Request, error: query.QueryError) -> JSONResponse:
        status = 503 if error.kind == "busy" else 422
        return JSONResponse({"detail": str(error), "kind": error.kind}, status_code=status)

    @app.exception_handler(Unavailable)
    async def _unavailable(_: Request, error: Unavailable) -> JSONResponse:
        return JSONResponse({"detail": str(error)}, status_code=501)

    @app.get("/health", response_model=Health, tags=["service"])
    def health() -> Health:
        return Health(scenes=len(store), loaded_in_seconds=round(report.seconds, 4), dropped=report.dropped,
                      available=service.available())

    @app.post("/scenes", status_code=201, response_model=SceneCreated, responses=_ERRORS | {
        413: {"model": ErrorBody, "description": "body too large"},
        501: {"model": ErrorBody, "description": "perception unavailable"}},
        openapi_extra=_SCENE_BODY, tags=["scenes"])
    async def post_scene(request: Request) -> SceneCreated:
        """Store a scene (JSON) or the scene perceived in a point cloud; answer its facts and narratives."""
        content_type = request.headers.get("content-type", "").split(";")[0].strip().lower()
        if content_type == "multipart/form-data":
            try:
                form = await request.form()
            except Exception as error:  # malformed multipart: the client's mistake
                raise SceneError(f"malformed multipart body: {error}") from None
            uploads = [value for value in form.values() if not isinstance(value, str)]
            if not uploads:
                raise SceneError("the multipart body has no file part")
            body = await uploads[0].read()
            file_name = uploads[0].filename
            await form.close()
        else:
            body = await request.body()
            file_name = None
        if not body.strip():
            raise SceneError("the body is empty: send a scene JSON or a PCD/PLY point cloud")
        if content_type.endswith("json") or body.lstrip()[:1] in (b"{", b"["):
            value = parse_json(body)
            return await run_in_threadpool(service.add_json, value)
        suffix = cloud_suffix(body)
        if suffix is None:
            raise SceneError("the body is neither a scene JSON nor a PCD/PLY point cloud")
        return await run_in_threadpool(service.add_cloud, body, suffix, file_name)

    @app.get("/scenes", response_model=SceneList, tags=["scenes"])
    def list_scenes(tag: str | None = Query(None, max_length=200), offset: int = Query(0, ge=0),
                    limit: int = Query(1000, ge=1, le=100_000)) -> SceneList:
        return service.summaries(tag, offset, limit)

    @app.get("/scenes/{scene_id}", response_model=StoredSceneOut, responses=_ERRORS, tags=["scenes"])
    def get_scene(scene_id: str) -> StoredSceneOut:
        return service.stored(scene_id)

    @app.delete("/scenes/{scene_id}", response_model=Deleted, responses=_ERRORS, tags=["scenes"])
    def delete_scene(scene_id: str) -> Deleted:
        service.delete(scene_id)
        return Deleted(id=scene_id)

    @app.get("/scenes/{scene_id}/describe", response_model=Description, response_model_exclude_none=True,
             responses=_ERRORS, tags=["scenes"])
    async def describe(scene_id: str, saliency: Saliency = "both", style: Style = "paper") -> Description:
        """The scene's narratives A and B (cached: a stored scene never changes)."""
        narratives = service.cached_narratives(scene_id, saliency, style)
        if narratives is None:
            narratives = await run_in_threadpool(service.narratives, scene_id, saliency, style)
        return Description(id=scene_id, narratives=narratives)

    @app.get("/scenes/{scene_id}/facts", response_class=PlainTextResponse, responses=_ERRORS | {
        200: {"content": {"text/plain": {}}, "description": "Prolog text that swipl consults"}}, tags=["scenes"])
    def facts(scene_id: str) -> Response:
        return PlainTextResponse(service.facts_text(scene_id))

    @app.get("/scenes/{scene_id}/render", response_class=Response, responses=_ERRORS | {
        200: {"content": {"image/png": {}, "image/svg+xml": {}}, "description": "the picture"}}, tags=["scenes"])
    async def render(request: Request, scene_id: str, view: View = "both",
                     picture_format: Annotated[PictureFormat, Query(alias="format")] = "png") -> Response:
        """The top view (LoRS and DRS regions, Figs. 6 and 7) and/or the camera view of a stored scene."""
        picture = service.cached_picture(scene_id, view, picture_format)
        if picture is None:
            picture = await run_in_threadpool(service.picture, scene_id, view, picture_format)
        # A stored scene never changes, but an id can name another scene in another store.
        tag = '"' + hashlib.sha256(picture).hexdigest()[:32] + '"'
        headers = {"etag": tag, "cache-control": "no-cache"}
        if request.headers.get("if-none-match") == tag:
            return Response(status_code=304, headers=headers)
        return Response(picture, media_type=MEDIA_TYPES[picture_format], headers=headers)

    @app.post("/ask", response_model=Answer | QueryAnswer, responses=_ERRORS | {
        501: {"model": ErrorBody, "description": "questions unavailable"}}, tags=["reasoning"])
    def ask(request: AskRequest) -> Answer | QueryAnswer:
        """An English question (answered in English) or a Prolog goal (run in the sandbox) about a scene."""
        return service.ask(request)

    @app.get("/diff", response_model=DiffOut, responses=_ERRORS | {
        501: {"model": ErrorBody, "description": "diffs unavailable"}}, tags=["reasoning"])
    def diff(before: str = Query(..., max_length=40), after: str = Query(..., max_length=40)) -> DiffOut:
        """What changed from scene ``before`` to scene ``after``, and a plan to put it back."""
        return service.diff(before, after)

    @app.get("/", include_in_schema=False)
    def page() -> FileResponse:
        """The single-page web UI (plain HTML and JavaScript in server/static)."""
        return FileResponse(STATIC / "index.html")

    app.mount("/static", StaticFiles(directory=STATIC), name="static")

    # SceneIn documents the JSON body of POST /scenes, which the route reads itself (it also takes clouds).
    components = app.openapi()["components"]["schemas"]
    scene_schema = SceneIn.model_json_schema(ref_template="#/components/schemas/{model}")
    for name, schema in scene_schema.pop("$defs", {}).items():
        components.setdefault(name, schema)
    components["SceneIn"] = scene_schema
    return app
