"""Perceiving a stored scene's kept clusters again (``POST /scenes/{id}/perceive``, server/teaching.py's
``perceive_kept``) asks the model's two stages as perceiving the cloud did: a cluster the first stage sets
aside for its size is the fallback stage's object there too (issue 17's cascade), on a real capture."""

from __future__ import annotations

from qsn3d.perception.capture import Perceived
from qsn3d.server.capture import perceive_file
from qsn3d.server.stored_scenes import SceneClusters
from qsn3d.server.teaching import cluster_records, perceive_kept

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
