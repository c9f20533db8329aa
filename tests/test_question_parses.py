"""kb/reasoning.py remembers, per question text, whether a question is about the stored scenes (its parse
decides), so that a service asked the same question again parses it once, not twice; new words
(kb/api.py use_category_words) forget what it remembered."""

from __future__ import annotations

import json
from pathlib import Path

from qsn3d.kb import api, reasoning

ROOT = Path(__file__).resolve().parent.parent
SCENE = json.loads((ROOT / "scenes" / "living-room.json").read_text())


def stored(n: int, x: float) -> dict:
    scene = json.loads(json.dumps(SCENE))
    scene["id"] = f"s{n}"
    stool = next(o for o in scene["objects"] if o["id"] == "stool")
    stool["centre"][0] = x
    return scene


def test_a_remembered_parse_answers_as_a_fresh_one() -> None:
    before, after = stored(1, 1.2), stored(2, -2.0)
    scenes = {"s1": before, "s2": after}
    for question in ["has the stool moved?", "where is the stool?", "what changed?"]:
        reasoning.forget_parses()
        fresh = reasoning.ask(question, after, scenes=scenes)
        again = reasoning.ask(question, after, scenes=scenes)       # the parse remembered
        assert again == fresh
    moved = reasoning.ask("has the stool moved?", after, scenes=scenes)["answer"]
    assert moved.startswith("Yes"), moved                            # about the stored scenes: handed over
    assert reasoning._needs_scenes("has the stool moved?") is True
    assert reasoning._needs_scenes("where is the stool?") is False


def test_new_words_forget_the_remembered_parses() -> None:
    reasoning.ask("where is the stool?", SCENE, scenes={})
    assert reasoning._needs_scenes.cache_info().currsize > 0
    api.use_category_words(None)
    assert reasoning._needs_scenes.cache_info().currsize == 0
