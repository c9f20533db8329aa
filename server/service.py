"""The service object: stored scenes (server/store.py) and what the knowledge base (kb/) and
perception (server/capture.py) derive from them, cached.

Derived results are pure functions of a stored scene (and the request's options), and stored
scenes never change, so they are cached per scene. The routes (server/routes/) only translate
HTTP to calls of :class:`SceneService`.
"""

from __future__ import annotations

import itertools
import tempfile
import threading
from collections.abc import Iterator, Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from qsn3d.kb import api, narrative, query, reasoning
from qsn3d.kb.fact_text import prolog_text
from qsn3d.kb.scene_format import SceneError, validate_scene
from qsn3d.server.bodies import check_size, time_stamp
from qsn3d.server.cache import LRUCache
from qsn3d.server.schemas import (
    Answer,
    AskRequest,
    DiffOut,
    Narratives,
    QueryAnswer,
    SceneCreated,
    SceneList,
    SceneSummary,
    StoredSceneOut,
)
from qsn3d.server.store import SceneClusters, SceneStore, StoredScene, StoreError
from qsn3d.server.teaching import Models, cluster_records, models_directory

PICTURE_CACHE_SIZE = 256  # pictures are 50-300 kB each: far fewer than the facts and narratives
_services = itertools.count(1)   # each service's keys for the sandbox's remembered facts are its own


class NotFound(LookupError):
    """An unknown scene id (404)."""


def iso(time_stamp: float) -> str:
    return datetime.fromtimestamp(time_stamp, UTC).isoformat(timespec="milliseconds").replace("+00:00", "Z")


class SceneService:
    """Stored scenes and what the knowledge base derives from them."""

    def __init__(self, store: SceneStore, cache_size: int = 8192, query_limits: query.QueryLimits | None = None,
                 models_dir: str | Path | None = None) -> None:
        self.store = store
        # The models trained here and the active one (server/teaching.py), by default beside the store.
        self.models = Models(models_dir if models_dir is not None else
                             models_directory(getattr(store, "data_dir", None) or getattr(store, "url", "")))
        self.models.restore_words()
        self._perceived_by = LRUCache(cache_size)   # scene id -> the model that perceived it (never changes)
        self.query_limits = query_limits or query.QueryLimits()
        self._facts = LRUCache(cache_size)
        self._narratives = LRUCache(cache_size)
        self._diffs = LRUCache(cache_size)
        self._pictures = LRUCache(min(cache_size, PICTURE_CACHE_SIZE))
        # The clusters perception set aside in the scenes stored here (a scene's "rejected"): no objects and
        # no facts, shown greyed in the camera view. The store keeps a scene's objects only, so they are
        # known to the process that stored the scene, until it stops (issue 17, part 2).
        self._rejected = LRUCache(cache_size)
        # matplotlib's rc settings, which render_scene sets while it saves, are process-global.
        self._render_lock = threading.Lock()
        # What names a stored scene's content for the sandbox (kb/query.py remembers its facts under it):
        # this service, and how many scenes it has forgotten (a scene id never names other content, but a
        # store opened again from another file may give an id other content: it is forgotten then).
        self._service_key = f"service{next(_services)}"
        self._forgotten = 0

    def categories(self) -> list[str]:
        """The categories the knowledge base can name: a stored object must have one of them."""
        return sorted(api.category_table())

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

    def add_json(self, value: Any, clusters: SceneClusters | None = None) -> SceneCreated:
        check_size(value)
        checked = validate_scene(value)
        if "name" not in checked and "id" in value:
            checked["name"] = checked["id"]          # the client's id becomes the name
        stamp = time_stamp(value.get("time"))
        # Derive before storing: a scene the knowledge base cannot take is refused, not stored.
        facts = api.fact_clauses(checked)
        narratives = self._narratives_of(checked, "both", "paper")
        try:
            stored = self.store.add(checked, stamp, clusters)
        except StoreError as error:
            raise SceneError(str(error)) from None
        self._facts.put(stored.id, facts)
        self._narratives.put((stored.id, "both", "paper"), narratives)
        rejected = checked.get("rejected", [])
        if rejected:
            self._rejected.put(stored.id, rejected)
        model = clusters.model if clusters is not None else None
        self._perceived_by.put(stored.id, (model,))
        return SceneCreated(id=stored.id, objects=stored.objects, facts=facts, narratives=narratives,
                            rejected=rejected, model=model)

    def add_cloud(self, data: bytes, suffix: str, file_name: str | None = None, *,
                  options: dict[str, Any] | None = None, colour: bytes | None = None) -> SceneCreated:
        """Store the scene perceived in a point cloud (or a depth image: ``options`` its intrinsics and depth
        scale, ``colour`` the colour image registered to it) with the active model, named after its file when
        it came as one, with its clusters (server/teaching.py) and the model's name."""
        # Imported on the first upload: perception pulls in Open3D and scikit-learn (about 1.5 s of
        # start-up), which a service that is only sent scene JSON never needs.
        from qsn3d.server.capture import perceive_file

        model, model_path = self.models.active_path()
        what = "the point cloud" if options is None else "the depth image"
        with tempfile.TemporaryDirectory(prefix="qsn3d-upload-") as directory:
            # X_depth.png beside X_colour.png: the colour image read_capture takes for a depth image.
            path = Path(directory) / (f"upload{suffix}" if options is None else f"upload_depth{suffix}")
            path.write_bytes(data)
            if colour is not None:
                (Path(directory) / "upload_colour.png").write_bytes(colour)
            try:
                perceived = perceive_file(str(path), model_path, details=True,  # with the clusters set aside
                                          options=options)
                scene = perceived.scene
                kept = SceneClusters(model, cluster_records(perceived, (options or {}).get("intrinsics")))
            except (ValueError, OSError) as error:
                reason = str(error).replace(f"{Path(directory) / 'upload_colour.png'}: ", "the colour image: ")
                raise SceneError(f"{what} could not be perceived: {reason.replace(f'{path}: ', '')}") from None
        name = Path(file_name).stem[:200] if file_name else ""
        if name and isinstance(scene, dict) and "name" not in scene:
            scene["name"] = name
        return self.add_json(scene, kept)

    def perceived_by(self, identifier: str) -> str | None:
        """The model that perceived a stored scene (None: posted as JSON)."""
        cached = self._perceived_by.get(identifier)
        if cached is None:
            kept = self.store.clusters(identifier)
            cached = (kept.model if kept is not None else None,)
            self._perceived_by.put(identifier, cached)
        return cached[0]

    def delete(self, identifier: str) -> None:
        found = self.store.delete(identifier)
        self._forget(identifier)      # also when another process deleted it first
        if not found:
            raise NotFound(f"no stored scene {identifier[:40]!r}")

    def follow_store(self) -> None:
        """Bring the stored scenes up to date with what other processes (workers) stored or deleted."""
        for identifier in self.store.refresh():
            self._forget(identifier)

    def _forget(self, identifier: str) -> None:
        self._forgotten += 1
        for cache in (self._facts, self._narratives, self._pictures, self._rejected, self._perceived_by):
            cache.drop(lambda key: key == identifier or (isinstance(key, tuple) and key[0] == identifier))
        self._diffs.drop(lambda key: identifier in key)

    def summaries(self, tag: str | None, offset: int, limit: int) -> SceneList:
        scenes = [s for s in self.store.all() if tag is None or tag in s.tags]
        page = scenes[offset:offset + limit]
        return SceneList(count=len(scenes), scenes=[
            SceneSummary(id=s.id, name=s.name, tags=s.tags, time=iso(s.time), objects=len(s.objects)) for s in page])

    def stored(self, identifier: str) -> StoredSceneOut:
        s = self.scene(identifier)
        return StoredSceneOut(id=s.id, name=s.name, tags=s.tags, time=iso(s.time), params=s.params,
                              objects=s.objects, rejected=self._rejected.get(s.id) or [], model=self.perceived_by(s.id))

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

    @staticmethod
    def _narratives_of(scene: dict[str, Any], saliency: str, style: str) -> Narratives:
        texts = narrative.narratives(scene, saliency=saliency, style=style)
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
            scene = stored.scene
            if self._rejected.get(identifier):
                scene = {**scene, "rejected": self._rejected.get(identifier)}
            # Imported on the first picture: matplotlib adds about a second to start-up.
            from qsn3d.server.render import render_scene

            with self._render_lock, tempfile.TemporaryDirectory(prefix="qsn3d-picture-") as directory:
                path = render_scene(scene, Path(directory) / f"picture.{picture_format}", view=view)
                cached = path.read_bytes()
            self._pictures.put(key, cached)
        return cached

    # -- questions, goals, diffs -------------------------------------------------------------

    def _target(self, identifier: str | None) -> StoredScene:
        return self.latest() if identifier is None else self.scene(identifier)

    def ask(self, request: AskRequest) -> Answer | QueryAnswer:
        if request.query is not None:
            # A goal may read the categories' knowledge (kb/sandbox.pl): the active model's size ranges first
            # (stated again only when the active model changed or a scene was perceived meanwhile).
            self.models.state_active_ranges()
            if request.scene is None and self.store.latest() is None:   # no scene yet: the knowledge only
                return QueryAnswer(**query.run_query(request.query, {"objects": []}, self.query_limits))
        target = self._target(request.scene)
        if request.query is not None:
            key = f"{self._service_key}.{self._forgotten}:{target.id}"
            return QueryAnswer(**query.run_query(request.query, target.scene, self.query_limits, key=key))
        every = self.store.all()
        # Most questions are about one scene: the stored ones are made scene dicts only when the question
        # is about them (kb/reasoning.py asks its parse first), not for every question.
        result = reasoning.ask(request.question, target.scene, scenes=_StoredScenes(every),
                               times=_StoredTimes(every))
        return Answer(answer=result["answer"], facts=list(result.get("facts", [])))

    def diff(self, before: str, after: str) -> DiffOut:
        key = (before, after)
        cached = self._diffs.get(key)
        if cached is None:
            first, second = self.scene(before), self.scene(after)
            result = reasoning.diff(first.scene, second.scene)
            cached = DiffOut(**result)
            self._diffs.put(key, cached)
        return cached


class _StoredScenes(Mapping[str, dict[str, Any]]):
    """Stored scenes by id, oldest first, each made the knowledge base's scene dict when it is read."""

    def __init__(self, scenes: list[StoredScene]) -> None:
        self._scenes = {s.id: s for s in scenes}

    def __getitem__(self, identifier: str) -> dict[str, Any]:
        return self._scenes[identifier].scene

    def __iter__(self) -> Iterator[str]:
        return iter(self._scenes)

    def __len__(self) -> int:
        return len(self._scenes)


class _StoredTimes(_StoredScenes, Mapping[str, float]):  # type: ignore[misc]
    """The stored scenes' time stamps by id."""

    def __getitem__(self, identifier: str) -> float:  # type: ignore[override]
        return self._scenes[identifier].time
