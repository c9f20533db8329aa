"""Perceiving a stored scene's kept clusters again (``POST /scenes/{id}/perceive``, server/teaching.py's
``perceive_kept``) asks the model's two stages as perceiving the cloud did: a cluster the first stage sets
aside for its size is the fallback stage's object there too (issue 17's cascade), on a real capture; the kept
clusters are read by the function that read the cloud's (perception/capture.py read_clusters), batched."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from qsn3d.perception.capture import ClusterCloud, Perceived, load_model, read_clusters
from qsn3d.server.capture import perceive_file
from qsn3d.server.stored_scenes import SceneClusters
from qsn3d.server.teaching import cluster_cloud, cluster_records, perceive_kept

from tests.support import SHARED_REFERENCE, needs_reference

F5 = SHARED_REFERENCE / "real" / "nyu_diningroom_f5_depth.pgm"


@needs_reference(F5)
def test_kept_clusters_are_perceived_with_the_fallback_stage_too() -> None:
    perceived = perceive_file(F5, details=True)
    assert isinstance(perceived, Perceived)
    first = {reading.candidates[0][0] for reading in perceived.readings if reading.candidates}
    by_fallback = [obj for obj in perceived.scene["objects"] if obj["category"] not in first]
    # f5's sofa is no category of the first stage (the paper's seven): only the fallback stage names it
    assert any(obj["category"] == "sofa" for obj in perceived.scene["objects"])
    assert by_fallback, "the capture no longer has an object of the fallback stage: pick another"
    again, records = perceive_kept(SceneClusters(None, cluster_records(perceived)), None, "f5-again")
    categories = sorted(obj["category"] for obj in again["objects"])
    assert "sofa" in categories
    # every fallback object of the cloud is there again, at the same place, in the same category
    for obj in by_fallback:
        assert any(other["category"] == obj["category"] and other["centre"] == obj["centre"]
                   for other in again["objects"]), (obj, again["objects"])
    assert len(records) == len(perceived.clusters)


@needs_reference(F5)
def test_kept_clusters_are_read_as_the_clouds_were_in_one_svm_call_a_stage(monkeypatch: pytest.MonkeyPatch) -> None:
    # perception/capture.py read_clusters reads the segmentation's clusters and the kept ones alike: the kept
    # points (2 cm cubes and their counts) give each stage's probabilities and the sizes of the cloud's clusters.
    perceived = perceive_file(F5, details=True)
    assert isinstance(perceived, Perceived)
    records = cluster_records(perceived)
    classifier = load_model(None)
    assert classifier.fallback is not None
    calls = {"first": 0, "fallback": 0}
    for stage, model in (("first", classifier), ("fallback", classifier.fallback)):
        def counted(features: np.ndarray, stage: str = stage, answer: Any = model.predict_proba) -> np.ndarray:
            calls[stage] += 1
            return answer(features)
        monkeypatch.setattr(model, "predict_proba", counted)
    readings = read_clusters(classifier, [ClusterCloud(*cluster_cloud(record), record["centre"], record["size"],
                                                       record["points"]) for record in records])
    assert calls == {"first": 1, "fallback": 1}     # every cluster of the frame at once, each stage
    assert len(readings) == len(perceived.readings) >= 5
    for kept, original in zip(readings, perceived.readings, strict=True):
        assert bool(kept.candidates) == bool(original.candidates)
        for ours, theirs in ((kept.candidates, original.candidates),
                             (kept.fallback_candidates, original.fallback_candidates)):
            assert dict(ours).keys() == dict(theirs).keys()
            assert all(abs(dict(ours)[name] - p) < 1e-4 for name, p in theirs), (ours, theirs)
        assert all(abs(kept.size[measure] - original.size[measure]) < 1e-3 for measure in original.size)
        assert kept.centre == [round(v, 4) for v in original.centre] and kept.points == original.points
