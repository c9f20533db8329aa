"""The web page in a real browser: Debian's Chromium, headless, driven by playwright, against a real
`qsn3d serve` (uvicorn subprocess on a free port, a store of its own).

Nothing is installed here: scripts/setup.sh installs the `chromium` Debian package and the
`playwright` Python package (the dev extra). Playwright's own browser builds cannot be downloaded on
this machine, so the system Chromium is launched through ``executable_path``. Screenshots go to
artifacts/ (ignored by git).
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest

from tests.support import Server

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = Path("/usr/bin/chromium")
ARTIFACTS = ROOT / "artifacts"
LIVING_ROOM = ROOT / "scenes" / "living-room.json"
PUBLISHED = sorted((ROOT / "scenes" / "published").glob("*.json"))
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]
TIMEOUT_MS = 90_000  # the first narrative or picture of a fresh server loads Prolog and matplotlib


def _sync_playwright() -> Any:
    if not CHROMIUM.exists():
        pytest.skip(f"no Chromium at {CHROMIUM}: the browser test needs Debian's chromium package "
                    "(scripts/setup.sh installs it; apt-get install chromium)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.skip("the playwright Python package is missing: the browser test needs it "
                    "(scripts/setup.sh installs the dev extra; pip install playwright)")
    return sync_playwright


@pytest.fixture(scope="module")
def browser_page(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Any, Server]]:
    sync_playwright = _sync_playwright()
    base = tmp_path_factory.mktemp("web-ui")
    ARTIFACTS.mkdir(exist_ok=True)
    server = Server(base / "data")
    try:
        with sync_playwright() as playwright:
            context = playwright.chromium.launch_persistent_context(
                str(base / "chromium-profile"), executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS,
                viewport={"width": 1400, "height": 1000})
            try:
                page = context.pages[0] if context.pages else context.new_page()
                page.set_default_timeout(TIMEOUT_MS)
                yield page, server
            finally:
                context.close()
    finally:
        server.stop()


def wait_for_pictures(page: Any, *ids: str) -> None:
    """Until each <img> has loaded a picture (naturalWidth > 0)."""
    for element in ids:
        page.wait_for_function(
            "id => { const img = document.getElementById(id); return img.complete && img.naturalWidth > 0; }",
            arg=element)


def upload(page: Any, path: Path) -> str:
    """Upload ``path`` through the page's file input; the id the page then shows."""
    previous = page.evaluate("location.hash")
    page.set_input_files("#upload-file", str(path))
    page.click("#upload-button")
    page.wait_for_function("old => location.hash.startsWith('#/scene/') && location.hash !== old", arg=previous)
    page.wait_for_function("() => !['', '…'].includes(document.getElementById('narrative-a').textContent)")
    return page.evaluate("decodeURIComponent(location.hash.slice('#/scene/'.length))")


def test_upload_narratives_ask_and_diff(browser_page: tuple[Any, Server], tmp_path: Path) -> None:
    from playwright.sync_api import expect

    page, server = browser_page
    api = httpx.Client(base_url=server.url, timeout=60)
    page.goto(server.url + "/")
    page.wait_for_selector("body[data-ready='true']")
    expect(page.locator("#welcome-view")).to_be_visible()

    # Upload the bundled scene; narratives A and B appear, as the API gives them, with both pictures.
    first = upload(page, LIVING_ROOM)
    narratives = api.get(f"/scenes/{first}/describe").json()["narratives"]
    expect(page.locator("#narrative-a")).to_have_text(narratives["A"])
    expect(page.locator("#narrative-b")).to_have_text(narratives["B"])
    expect(page.locator("#facts")).to_contain_text("location_wrt_observer(armchair, left).")
    expect(page.locator(f"#scene-list a[data-id='{first}']")).to_be_visible()
    wait_for_pictures(page, "picture-top", "picture-camera")

    # An English question, answered in English.
    page.fill("#ask-input", "where is the stool?")
    page.click("#ask-button")
    expected = api.post("/ask", json={"question": "where is the stool?", "scene": first}).json()["answer"]
    expect(page.locator(".answer-entry").first.locator(".english-answer")).to_have_text(expected)
    assert "stool" in expected.lower()

    # A Prolog goal, answered with its bindings.
    page.check("input[name='ask-kind'][value='query']")
    page.fill("#ask-input", "location_wrt_observer(O, left)")
    page.click("#ask-button")
    latest = page.locator(".answer-entry").first
    expect(latest.locator(".prolog-answer")).to_have_text("2 answers")
    expect(latest.locator("th")).to_have_text(["O"])
    expect(latest.locator("td")).to_have_text(["armchair", "bin"])
    expect(page.locator(".english-answer")).to_have_text(expected)  # the earlier answer stays, below
    page.screenshot(path=str(ARTIFACTS / "web-ui-scene.png"), full_page=True)

    # The API's reasons for refusing are shown in the page.
    page.fill("#ask-input", "shell(ls)")
    page.click("#ask-button")
    expect(page.locator("#error")).to_be_visible()
    expect(page.locator("#error-text")).to_contain_text("422: refused: shell/1 is not allowed")
    page.click("#error-close")
    expect(page.locator("#error")).to_be_hidden()

    # A second scene, the armchair moved to the right; the diff view shows what changed and the plan.
    moved = json.loads(LIVING_ROOM.read_text())
    moved["id"] = "Living room, armchair moved to the right"
    moved.pop("name", None)
    moved["objects"][0]["centre"] = [1.2, 0.55, 3.2]
    moved_path = tmp_path / "living-room-moved.json"
    moved_path.write_text(json.dumps(moved))
    second = upload(page, moved_path)
    assert second != first
    page.click("#nav-diff")
    expect(page.locator("#diff-view")).to_be_visible()
    page.select_option("#diff-before", first)
    page.select_option("#diff-after", second)
    page.click("#diff-button")
    diff = api.get("/diff", params={"before": first, "after": second}).json()
    expect(page.locator("#diff-text")).to_have_text(diff["text"])
    expect(page.locator("#diff-plan")).to_have_text("\n".join(diff["plan"]))
    expect(page.locator("#diff-changes")).to_contain_text("moved(armchair")
    expect(page.locator("#diff-steps li")).to_have_text([step["text"] for step in diff["steps"]])
    expect(page.locator("#diff-verified")).to_contain_text("Checked")
    wait_for_pictures(page, "diff-picture-before", "diff-picture-after")
    page.screenshot(path=str(ARTIFACTS / "web-ui-diff.png"), full_page=True)

    # An unknown scene: the 404's reason is on the page.
    page.goto(server.url + "/#/scene/s999")
    expect(page.locator("#error-text")).to_contain_text("404: no stored scene 's999'")
    api.close()


def test_published_scenes_and_a_point_cloud(browser_page: tuple[Any, Server]) -> None:
    """Every published-scene reconstruction, and the bundled living-room cloud, through the page."""
    from playwright.sync_api import expect

    page, server = browser_page
    page.goto(server.url + "/")
    page.wait_for_selector("body[data-ready='true']")
    uploads = list(PUBLISHED)
    with httpx.Client(base_url=server.url, timeout=60) as api:
        if api.get("/health").json()["available"]["perception"]:
            uploads.append(ROOT / "scenes" / "living-room.pcd")
        for path in uploads:
            identifier = upload(page, path)
            narratives = api.get(f"/scenes/{identifier}/describe").json()["narratives"]
            expect(page.locator("#narrative-a")).to_have_text(narratives["A"])
            expect(page.locator("#narrative-b")).to_have_text(narratives["B"])
            wait_for_pictures(page, "picture-top", "picture-camera")
            expect(page.locator("#error")).to_be_hidden()
            if path.suffix == ".pcd":
                expect(page.locator("#scene-title")).to_have_text(f"{identifier} — living-room")
                page.screenshot(path=str(ARTIFACTS / "web-ui-point-cloud.png"), full_page=True)


def _room_with_a_column(path: Path) -> None:
    """The bundled living-room cloud with a column 2.6 m tall standing on its floor (1.5 m right, 4 m ahead):
    no furniture is that tall, so perception sets it aside."""
    import numpy as np
    from qsn3d.perception.cloud_io import read_cloud, write_pcd
    from qsn3d.server.capture import camera_to_floor

    source = ROOT / "scenes" / "living-room.pcd"
    cloud = read_cloud(source)
    to_floor = camera_to_floor(source)
    points = cloud.points[np.isfinite(cloud.points).all(axis=1)]
    floor_height = float(np.percentile((points @ to_floor[:3, :3].T + to_floor[:3, 3])[:, 1], 99))  # y down

    def grid(low: float, high: float) -> np.ndarray:
        return np.arange(low, high, 0.01)

    across, up = np.meshgrid(grid(1.35, 1.65), grid(floor_height - 2.6, floor_height))
    along, up_side = np.meshgrid(grid(3.85, 4.15), grid(floor_height - 2.6, floor_height))
    column = np.vstack([np.c_[across.ravel(), up.ravel(), np.full(across.size, 3.85)],
                        np.c_[np.full(along.size, 1.35), up_side.ravel(), along.ravel()]])
    back = np.linalg.inv(to_floor)
    write_pcd(path, np.vstack([points, column @ back[:3, :3].T + back[:3, 3]]))


def test_clusters_set_aside_are_greyed_in_the_camera_view(browser_page: tuple[Any, Server], tmp_path: Path) -> None:
    """Issue 17, part 2: a point cloud with a column no furniture can be: the page says it was set aside and
    why, and the camera view draws its box greyed and dashed, apart from the objects."""
    from playwright.sync_api import expect

    page, server = browser_page
    with httpx.Client(base_url=server.url, timeout=60) as api:
        if not api.get("/health").json()["available"]["perception"]:
            pytest.skip("the service has no perception")
        path = tmp_path / "room-with-a-column.pcd"
        _room_with_a_column(path)
        page.goto(server.url + "/")
        page.wait_for_selector("body[data-ready='true']")
        identifier = upload(page, path)
        expect(page.locator("#upload-status")).to_contain_text("(4 objects, 1 set aside, perceived with bundled)")
        expect(page.locator("#rejected-list li")).to_have_count(1)
        expect(page.locator("#rejected-list li")).to_contain_text("set aside: too tall for furniture: 2.")
        wait_for_pictures(page, "picture-top", "picture-camera")
        expect(page.locator("#error")).to_be_hidden()
        stored = api.get(f"/scenes/{identifier}").json()
        assert [cluster["reason"][:23] for cluster in stored["rejected"]] == ["too tall for furniture:"]
        assert len(stored["objects"]) == 4
        camera = api.get(f"/scenes/{identifier}/render", params={"view": "camera", "format": "svg"}).text
        assert 'id="rejected-0"' in camera and "#9e9e9e" in camera  # greyed: (0.62, 0.62, 0.62)
        assert 'id="box-object_0"' in camera
        page.locator("#picture-camera").screenshot(path=str(ARTIFACTS / "web-ui-set-aside.png"))
        # Another scene has nothing set aside: the list is hidden again.
        page.goto(server.url + "/")
        page.wait_for_selector("body[data-ready='true']")
        upload(page, LIVING_ROOM)
        expect(page.locator("#rejected-list")).to_be_hidden()
