"""Teaching it your room through the web page (issue 16, part 4), in Debian's Chromium as tests/test_web_ui.py
drives it, against a real `qsn3d serve`: upload two frames of the NYU dining room (../shared/reference/real/;
f1 as its depth image with the intrinsics and the colour frame, f3 as its point cloud), label their clusters by
clicking them in the page's camera view (labels judged by eye from the colour frames, below), train a small
model (no bundled views: about 20 s), follow its progress bar to 100 %, make it active, describe f1 again with
it (the history keeps both), post f5 and read what the page shows; the API's reasons for what it refuses are
shown. And the same page when the service wants a token.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import httpx
import pytest

from tests.support import SHARED_REFERENCE, Server, needs_reference
from tests.test_web_ui import ARTIFACTS, browser_page  # noqa: F401  (browser_page is a fixture)

REAL = SHARED_REFERENCE / "real"
INTRINSICS = REAL / "nyu_diningroom_intrinsics.json"
MODEL = "dining-room"
MATCH = 0.4          # metres on the floor (x, z): a judged cluster is the stored cluster nearest to it
TRAINING_MS = 150_000

# What the clusters of f1 (its depth image, with colour) and f3 (its point cloud) are, judged by eye against
# nyu_diningroom_f1_color.png and f3_color.png from the page's camera view of the clusters: (x, z) of the
# cluster's floor-frame centre, and its category. Left unlabelled: f1's table with the far chairs (one blob,
# no one thing), f1's sofa seen over the table and the sliver of the chest of drawers at the far left, f3's
# chest of drawers (its only view), and the sofa pieces on f3's right.
JUDGED = {
    "f1": [((-1.32, 4.38), "wing-chair"),      # the wing-back armchair, beyond the table's left end
           ((0.05, 1.86), "dining-chair"),     # the second chair on the near side of the table
           ((-0.42, 2.38), "dining-chair"),    # the chair at the table's left end, seen from its side
           ((0.31, 1.16), "dining-chair"),     # the nearest chair, at the bottom of the frame
           ((-1.68, 2.99), "sideboard")],      # the edge of the sideboard at the frame's left border
    "f3": [((0.47, 3.54), "wing-chair"),       # the wing-back armchair from behind, in the middle
           ((-0.62, 2.32), "sideboard"),       # the sideboard on the left, with the silver on it
           ((0.72, 1.53), "dining-chair"),     # the dining chair at the front right
           ((1.25, 2.65), "dining-chair"),     # the chair at the table's far corner, on the right
           ((-0.80, 1.37), "clutter"),         # the wall at the left border (a 4 cm slab)
           ((1.77, 6.79), "clutter")],         # the door frame at the far end of the room
}


def _ready(page: Any, url: str) -> None:
    page.goto(url + "/")
    page.wait_for_selector("body[data-ready='true']")


def upload(page: Any, capture: Path, intrinsics: Path | None = None, colour: Path | None = None) -> str:
    """Upload a capture through the page (a depth image with its intrinsics and colour frame); the scene's
    id once its clusters are drawn in the camera view."""
    previous = page.evaluate("location.hash")
    page.set_input_files("#upload-file", str(capture))
    if intrinsics is not None:
        page.wait_for_selector("#depth-fields:not([hidden])")
        page.set_input_files("#upload-intrinsics", str(intrinsics))
    if colour is not None:
        page.set_input_files("#upload-colour", str(colour))
    page.click("#upload-button")
    page.wait_for_function("old => location.hash.startsWith('#/scene/') && location.hash !== old", arg=previous)
    identifier = page.evaluate("decodeURIComponent(location.hash.slice('#/scene/'.length))")
    page.wait_for_function("id => document.getElementById('cluster-view').dataset.scene === id", arg=identifier)
    return identifier


def judged_clusters(frame: str, clusters: list[dict]) -> dict[int, str]:
    """Each judged cluster's label goes to the stored cluster nearest to it on the floor, within
    :data:`MATCH`, one to one, nearest pairs first; every judged one must be there."""
    judged = JUDGED[frame]
    pairs = sorted((math.dist((c["centre"][0], c["centre"][2]), centre), c["n"], index)
                   for c in clusters for index, (centre, _) in enumerate(judged))
    clusters_taken, judged_taken, labels = set(), set(), {}
    for distance, n, index in pairs:
        if distance <= MATCH and n not in clusters_taken and index not in judged_taken:
            clusters_taken.add(n)
            judged_taken.add(index)
            labels[n] = judged[index][1]
    missing = [judged[i] for i in range(len(judged)) if i not in judged_taken]
    assert not missing, (f"{frame}: no cluster where these were judged (the segmentation changed?): {missing}; "
                         f"clusters: {[(c['n'], c['centre'], c['size']) for c in clusters]}")
    return labels


def click_cluster(page: Any, n: int, cells: list[list[int]]) -> None:
    """Click cluster ``n`` in the page's camera view: on one of its squares that no nearer cluster covers
    (the page draws the nearer on top), the squares nearest its middle first."""
    view = page.locator("#cluster-view")
    view.scroll_into_view_if_needed()
    box = view.bounding_box()
    scale = box["width"] / int(view.get_attribute("data-width") or 640)   # the capture's camera image
    middle = (sum(c for c, _ in cells) / len(cells), sum(r for _, r in cells) / len(cells))
    for column, row in sorted(cells, key=lambda cell: math.dist(cell, middle)):
        x, y = box["x"] + (column * 8 + 4) * scale, box["y"] + (row * 8 + 4) * scale
        hit = page.evaluate("([x, y]) => { const e = document.elementFromPoint(x, y);"
                            " const p = e && e.closest('path.cluster'); return p ? p.dataset.n : null; }", [x, y])
        if hit == str(n):
            page.mouse.click(x, y)
            return
    raise AssertionError(f"cluster {n} is hidden behind nearer ones everywhere in the camera view")


def label_by_clicking(page: Any, api: httpx.Client, scene: str, frame: str) -> dict[int, str]:
    """Label the judged clusters of ``scene`` through the page: a click in the camera view, then a category
    chosen from the list (typed when it is new) or the clutter button."""
    from playwright.sync_api import expect

    clusters = api.get(f"/scenes/{scene}/clusters", params={"cells": "true"}).json()["clusters"]
    assert all(c["cells"] and c["label"] is None for c in clusters)
    labels = judged_clusters(frame, clusters)
    cells = {c["n"]: c["cells"] for c in clusters}
    for n, category in labels.items():
        click_cluster(page, n, cells[n])
        expect(page.locator("#cluster-info")).to_contain_text(f"Cluster {n}: not labelled")
        if category == "clutter":
            page.click("#clutter-button")
        elif page.locator(f"#label-select option[value='{category}']").count():
            page.select_option("#label-select", category)       # one of the list
            page.click("#label-button")
        else:
            page.fill("#label-new", category)                   # a new one, typed
            page.click("#label-button")
        expect(page.locator("#label-status")).to_have_text(f"cluster {n} labelled {category}")
        expect(page.locator(f"#cluster-view text[data-n='{n}']")).to_have_text(f"{n}: {category}")
        expect(page.locator("#cluster-info")).to_contain_text(f"Cluster {n}: labelled {category}")
    stored = api.get(f"/scenes/{scene}/clusters").json()["clusters"]
    assert {c["n"]: c["label"] for c in stored if c["label"]} == labels
    assert "cells" not in stored[0]      # only on request
    return labels


@needs_reference(REAL / "nyu_diningroom_f5_depth.pgm")
def test_teach_the_dining_room_through_the_page(browser_page: tuple[Any, Server]) -> None:  # noqa: F811
    from playwright.sync_api import expect

    page, server = browser_page
    api = httpx.Client(base_url=server.url, timeout=120)
    _ready(page, server.url)
    expect(page.locator("#active-model")).to_have_text("bundled")

    # A depth image without its intrinsics: the service's reason, on the page; nothing stored.
    page.set_input_files("#upload-file", str(REAL / "nyu_diningroom_f1_depth.pgm"))
    expect(page.locator("#depth-fields")).to_be_visible()
    page.click("#upload-button")
    expect(page.locator("#error-text")).to_contain_text("422: a depth image needs its camera's intrinsics")
    expect(page.locator("#upload-status")).to_have_text("nyu_diningroom_f1_depth.pgm was not stored")
    assert api.get("/scenes").json()["count"] == 0

    # f1 as its depth image, f3 as its point cloud: each perceived with the bundled model, its clusters drawn.
    f1 = upload(page, REAL / "nyu_diningroom_f1_depth.pgm", INTRINSICS, REAL / "nyu_diningroom_f1_color.png")
    expect(page.locator("#error")).to_be_hidden()
    expect(page.locator("#scene-meta")).to_contain_text("perceived with bundled")
    expect(page.locator("#upload-status")).to_contain_text(f"stored nyu_diningroom_f1_depth.pgm as {f1}")
    view = api.get(f"/scenes/{f1}/clusters", params={"cells": "true"}).json()["view"]
    assert view == {"width": 640, "height": 480}   # NYU's 640x480, its squares with NYU's fx, cx (the API test)
    expect(page.locator("#cluster-view")).to_have_attribute("viewBox", "0 0 640 480")
    labelled = {"f1": label_by_clicking(page, api, f1, "f1")}

    # A name that is no category name: the 422 is shown, the cluster keeps no label.
    free = next(c for c in api.get(f"/scenes/{f1}/clusters", params={"cells": "true"}).json()["clusters"]
                if c["label"] is None)
    click_cluster(page, free["n"], free["cells"])
    page.fill("#label-new", "dining chair")
    page.click("#label-button")
    expect(page.locator("#error-text")).to_contain_text("422")
    expect(page.locator("#label-status")).to_have_text(f"cluster {free['n']} was not labelled")
    page.click("#error-close")

    f3 = upload(page, REAL / "nyu_diningroom_f3_from_depth.pcd")
    labelled["f3"] = label_by_clicking(page, api, f3, "f3")
    counts: dict[str, int] = {}
    for labels in labelled.values():
        for category in labels.values():
            counts[category] = counts.get(category, 0) + 1
    assert counts == {"wing-chair": 2, "dining-chair": 5, "sideboard": 2, "clutter": 2}, counts

    # Train a small model (the labelled views only); the progress bar from 0 % to 100 %.
    page.evaluate("""() => { window.progressShown = [];
        new MutationObserver(() => window.progressShown.push(document.getElementById('train-progress-text')
          .textContent)).observe(document.getElementById('train-progress-text'), {childList: true}); }""")
    page.fill("#train-name", "my room")                                 # not a name: refused, shown
    page.click("#train-button")
    expect(page.locator("#error-text")).to_contain_text("422")
    page.click("#error-close")
    page.fill("#train-name", MODEL)
    page.uncheck("#train-with-bundled")
    page.click("#train-button")
    expect(page.locator("#train-progress-text")).to_have_text(f"{MODEL}: 100 %", timeout=TRAINING_MS)
    expect(page.locator("#train-result")).to_contain_text(f"{MODEL} is ready, cross-validated accuracy")
    assert page.locator("#train-progress").get_attribute("value") == "100"
    shown = page.evaluate("window.progressShown")
    assert shown[0] == f"{MODEL}: 0 %" and shown[-1] == f"{MODEL}: 100 %", shown
    status = api.get(f"/models/{MODEL}").json()
    assert status["status"] == "ready" and status["progress"] == 1.0
    assert set(status["categories"]) == {"wing-chair", "dining-chair", "sideboard", "clutter"}
    expect(page.locator(f"#model-list li[data-name='{MODEL}']")).to_contain_text(f"{MODEL}: ready, accuracy")

    # The same name again: the 409's reason.
    page.click("#train-button")
    expect(page.locator("#error-text")).to_contain_text(f"409: there is a model '{MODEL}' already")
    page.click("#error-close")

    # Make it active: the page says so, and so does the service.
    page.click("#activate-button")
    expect(page.locator("#active-model")).to_have_text(MODEL)
    expect(page.locator("#train-result")).to_contain_text(f"{MODEL} is the active model")
    expect(page.locator("#model-list li.active")).to_have_attribute("data-name", MODEL)
    assert api.get("/models").json()["active"] == MODEL
    expect(page.locator(f"#cluster-view text[data-n='{next(iter(labelled['f3']))}']")).to_contain_text(
        next(iter(labelled["f3"].values())))
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "web-ui-teach.png"), full_page=True)
    page.locator("#teach-card").screenshot(path=str(ARTIFACTS / "web-ui-teach-card.png"))

    # f1 again with the taught model: a new scene, the one before kept (the history has both).
    page.click(f"#scene-list a[data-id='{f1}']")
    page.wait_for_function("id => document.getElementById('cluster-view').dataset.scene === id", arg=f1)
    n, category = next(iter(labelled["f1"].items()))
    expect(page.locator(f"#cluster-view text[data-n='{n}']")).to_have_text(f"{n}: {category}")   # kept
    page.select_option("#perceive-model", MODEL)
    page.click("#perceive-button")
    page.wait_for_function("old => location.hash !== old", arg=f"#/scene/{f1}")
    again = page.evaluate("decodeURIComponent(location.hash.slice('#/scene/'.length))")
    expect(page.locator("#scene-meta")).to_contain_text(f"perceived with {MODEL}")
    expect(page.locator("#scene-title")).to_contain_text(f"({MODEL})")
    expect(page.locator("#scene-list a")).to_have_count(3)
    described = api.get(f"/scenes/{again}/describe").json()["narratives"]
    expect(page.locator("#narrative-a")).to_have_text(described["A"])
    again_objects = api.get(f"/scenes/{again}").json()["objects"]
    assert {o["category"] for o in again_objects} & {"dining-chair", "wing-chair", "sideboard"}, again_objects

    # f5, posted after: perceived with the active model, which the page names.
    f5 = upload(page, REAL / "nyu_diningroom_f5_depth.pgm", INTRINSICS, REAL / "nyu_diningroom_f5_color.png")
    expect(page.locator("#scene-meta")).to_contain_text(f"perceived with {MODEL}")
    expect(page.locator("#upload-status")).to_contain_text(f"perceived with {MODEL}")
    stored = api.get(f"/scenes/{f5}").json()
    assert stored["model"] == MODEL
    described = api.get(f"/scenes/{f5}/describe").json()["narratives"]
    expect(page.locator("#narrative-a")).to_have_text(described["A"] or "(no narrative)")
    categories = ", ".join(o["category"] for o in stored["objects"])
    expect(page.locator("#scene-meta")).to_contain_text(f"{len(stored['objects'])} objects ({categories})")
    print(f"f5 with {MODEL}: {[(o['category'], o['centre']) for o in stored['objects']]}; A: {described['A']}")
    expect(page.locator("#error")).to_be_hidden()
    api.close()


def test_the_teaching_page_with_a_token(browser_page: tuple[Any, Server], tmp_path: Path) -> None:  # noqa: F811
    """A service with tokens: the page asks for one, then lists the models, uploads a cloud, labels a cluster
    with the write token; with a read token the 403's reason is shown and nothing is labelled."""
    from playwright.sync_api import expect

    from tests.test_auth import READ, WRITE, bearer, token_file

    capture = REAL / "nyu_diningroom_f3_from_depth.pcd"
    if not capture.exists():
        pytest.skip(f"no reference data at {capture}")
    page, _ = browser_page
    guarded = Server(tmp_path / "data", "--token-file", str(token_file(tmp_path)))
    try:
        page.goto(guarded.url + "/")
        page.wait_for_selector("#token-dialog[open]")
        page.fill("#token-input", WRITE)
        page.click("#token-button")
        page.wait_for_selector("body[data-ready='true']")
        expect(page.locator("#active-model")).to_have_text("bundled")
        scene = upload(page, capture)
        with httpx.Client(base_url=guarded.url, timeout=60, headers=bearer(READ)) as api:
            clusters = api.get(f"/scenes/{scene}/clusters", params={"cells": "true"}).json()["clusters"]
            first = clusters[0]
            click_cluster(page, first["n"], first["cells"])
            page.click("#clutter-button")
            expect(page.locator("#label-status")).to_have_text(f"cluster {first['n']} labelled clutter")
            assert api.get(f"/scenes/{scene}/clusters").json()["clusters"][0]["label"] == "clutter"

            page.evaluate(f"sessionStorage.setItem('qsn3d-token', '{READ}')")   # a read token may not label
            second = clusters[1]
            click_cluster(page, second["n"], second["cells"])
            page.click("#clutter-button")
            expect(page.locator("#error-text")).to_contain_text("403")
            expect(page.locator("#label-status")).to_have_text(f"cluster {second['n']} was not labelled")
            assert api.get(f"/scenes/{scene}/clusters").json()["clusters"][1]["label"] is None
    finally:
        guarded.stop()


@needs_reference(REAL / "nyu_diningroom_f1_depth.pgm")
def test_the_camera_view_is_the_capture_s_own(browser_page: tuple[Any, Server], tmp_path: Path) -> None:  # noqa: F811
    """A depth image of another size (NYU f1 at every other pixel, 320x240, its intrinsics halved) uploaded
    through the page: the camera view of its clusters is 320x240 (the intrinsics'), the squares fill it, and a
    click on one picks its cluster."""
    import json

    import numpy as np
    from PIL import Image
    from playwright.sync_api import expect

    depth = np.frombuffer((REAL / "nyu_diningroom_f1_depth.pgm").read_bytes()[-640 * 480 * 2:],
                          dtype=">u2").reshape(480, 640)
    half = tmp_path / "f1_half_depth.png"
    Image.fromarray((depth[::2, ::2] * 2).astype(np.uint16)).save(half)
    intrinsics = tmp_path / "f1_half_intrinsics.json"
    intrinsics.write_text(json.dumps({"width": 320, "height": 240, "fx": 259.0, "fy": 259.5, "cx": 162.5,
                                      "cy": 126.5}))
    page, _ = browser_page
    server = Server(tmp_path / "data")
    try:
        _ready(page, server.url)
        page.set_input_files("#upload-file", str(half))
        page.wait_for_selector("#depth-fields:not([hidden])")
        page.set_input_files("#upload-intrinsics", str(intrinsics))
        page.fill("#upload-depth-scale", "2000")
        page.click("#upload-button")
        page.wait_for_function("() => location.hash.startsWith('#/scene/')")
        scene = page.evaluate("decodeURIComponent(location.hash.slice('#/scene/'.length))")
        page.wait_for_function("id => document.getElementById('cluster-view').dataset.scene === id", arg=scene)
        with httpx.Client(base_url=server.url, timeout=60) as api:
            listing = api.get(f"/scenes/{scene}/clusters", params={"cells": "true"}).json()
        assert listing["view"] == {"width": 320, "height": 240}
        expect(page.locator("#cluster-view")).to_have_attribute("viewBox", "0 0 320 240")
        cells = [cell for c in listing["clusters"] for cell in c["cells"]]
        assert all(0 <= u < 40 and 0 <= v < 30 for u, v in cells) and max(v for _, v in cells) >= 20
        # The drawn squares span the view as the image's pixels do: the lowest square's bottom edge is as far
        # down the picture as in the image.
        box = page.locator("#cluster-view").bounding_box()
        lowest = page.evaluate("""() => Math.max(...[...document.querySelectorAll('#cluster-view path.cluster')]
            .map((p) => p.getBoundingClientRect().bottom))""")
        assert abs((lowest - box["y"]) / box["height"] - (max(v for _, v in cells) + 1) * 8 / 240) < 0.02
        first = max(listing["clusters"], key=lambda c: len(c["cells"]))
        click_cluster(page, first["n"], first["cells"])
        expect(page.locator("#cluster-info")).to_contain_text(f"Cluster {first['n']}: not labelled")
    finally:
        server.stop()
