"""Limits per client (server/limits.py, kb/query.py's FairSlots): at most N requests a second per token
or address (429 with Retry-After), and the sandbox's four goals shared fairly between clients. Over
real HTTP through uvicorn on loopback addresses; every load loop bounded in count and time."""

from __future__ import annotations

import asyncio
import json
import threading
import time
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import httpx
import pytest
from qsn3d.kb.query import FairSlots
from qsn3d.server.limits import FairAdmission, RateLimiter, retry_after

from tests.support import ROOT, Server

SCENE = json.loads((ROOT / "scenes" / "living-room.json").read_text())
FIRST = "first-client-token-0123456789"
SECOND = "second-client-token-0123456789"
RATE = 5
SLOW_GOAL = "between(1, inf, X), fail"     # runs until the sandbox's inference limit, about a second


# -- the bucket and the slots, with their own clocks and threads --------------------------------

def test_the_bucket_lets_bursts_of_n_pass_then_n_a_second() -> None:
    now = [100.0]
    limiter = RateLimiter(5, clock=lambda: now[0])
    assert [limiter.check("a") for _ in range(5)] == [0.0] * 5
    wait = limiter.check("a")
    assert 0 < wait <= 0.2 and retry_after(wait) == "1"
    assert limiter.check("b") == 0.0                      # another client has its own bucket
    now[0] += 0.2
    assert limiter.check("a") == 0.0 and limiter.check("a") > 0
    now[0] += 3600
    assert [limiter.check("a") for _ in range(5)] == [0.0] * 5    # a full bucket, never more than N
    assert limiter.check("a") > 0
    with pytest.raises(ValueError):
        RateLimiter(0)


def test_a_client_with_every_slot_cannot_keep_another_waiting() -> None:
    slots = FairSlots(4)
    for _ in range(4):
        assert slots.acquire("greedy", timeout=1)
    started: list[str] = []

    def take(client: str) -> None:
        if slots.acquire(client, timeout=10):
            started.append(client)

    waiting = [threading.Thread(target=take, args=("greedy",)) for _ in range(3)]
    for thread in waiting:
        thread.start()
    time.sleep(0.1)
    other = threading.Thread(target=take, args=("other",))
    other.start()
    time.sleep(0.1)
    assert started == []                   # every slot is taken
    slots.release("greedy")                # one of greedy's goals ends: the slot goes to the other client
    other.join(timeout=5)
    assert started == ["other"]
    slots.release("greedy")                # greedy runs 2 = ceil(4 / 2 clients): its waiting goals may not start
    time.sleep(0.2)
    assert started == ["other"]
    slots.release("other")                 # the other client is done: greedy's share is all four again
    deadline = time.monotonic() + 5
    while started.count("greedy") < 2 and time.monotonic() < deadline:
        time.sleep(0.01)
    assert started.count("greedy") == 2    # two free slots, three waiting: one still waits
    slots.release("greedy")
    for thread in waiting:
        thread.join(timeout=5)
    assert started.count("greedy") == 3
    assert not slots.acquire("late", timeout=0.1)   # 4 running (greedy's), nothing left


def test_a_client_alone_may_use_every_slot() -> None:
    slots = FairSlots(4)
    assert all(slots.acquire("only", timeout=1) for _ in range(4))
    assert not slots.acquire("only", timeout=0.05)
    for _ in range(4):
        slots.release("only")


def test_a_client_with_every_place_in_the_routes_cannot_keep_another_out() -> None:
    async def scenario() -> list[str]:
        admission = FairAdmission(capacity=4)
        entered: list[str] = []
        leave = [asyncio.Event() for _ in range(7)]

        async def request(client: str, number: int) -> None:
            async with admission.admit(client):
                entered.append(client)
                await leave[number].wait()

        greedy = [asyncio.create_task(request("greedy", n)) for n in range(6)]
        await asyncio.sleep(0.05)
        assert entered == ["greedy"] * 4          # alone, it may have every place; two wait
        other = asyncio.create_task(request("other", 6))
        await asyncio.sleep(0.05)
        assert entered == ["greedy"] * 4
        leave[0].set()                            # one of greedy's requests ends: the place is the other's
        await asyncio.sleep(0.05)
        assert entered == ["greedy"] * 4 + ["other"]
        leave[1].set()                            # greedy has 2 = ceil(4 / 2) in: its waiting ones stay out
        await asyncio.sleep(0.05)
        assert entered == ["greedy"] * 4 + ["other"]
        leave[6].set()                            # the other is done: greedy's share is all four again
        await asyncio.sleep(0.05)
        assert entered == ["greedy"] * 4 + ["other"] + ["greedy"] * 2
        for event in leave:
            event.set()
        await asyncio.wait_for(asyncio.gather(*greedy, other), timeout=5)
        return entered

    asyncio.run(scenario())


# -- over HTTP ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def limited(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    directory = tmp_path_factory.mktemp("limits")
    tokens = directory / "tokens"
    tokens.write_text(f"{FIRST} write\n{SECOND} read\n")
    tokens.chmod(0o600)
    running = Server(directory / "data", "--token-file", str(tokens), "--rate-limit", str(RATE))
    yield running
    running.stop()


def burst(client: httpx.Client, path: str, count: int, headers: dict[str, str] | None = None) -> list[httpx.Response]:
    return [client.get(path, headers=headers or {}) for _ in range(count)]


def test_over_the_rate_a_token_gets_429_with_retry_after(limited: Server) -> None:
    with httpx.Client(base_url=limited.url, timeout=30) as client:
        time.sleep(1.5)     # the buckets are full
        answers = burst(client, "/scenes", 4 * RATE, {"Authorization": f"Bearer {FIRST}"})
        codes = [a.status_code for a in answers]
        assert codes[:RATE] == [200] * RATE and 429 in codes
        refused = next(a for a in answers if a.status_code == 429)
        assert int(refused.headers["retry-after"]) >= 1 and "requests a second" in refused.json()["detail"]
        # Another token has its own bucket; /health and the page are never counted.
        assert client.get("/scenes", headers={"Authorization": f"Bearer {SECOND}"}).status_code == 200
        assert all(a.status_code == 200 for a in burst(client, "/health", 3 * RATE))
        time.sleep(1.1)
        assert client.get("/scenes", headers={"Authorization": f"Bearer {FIRST}"}).status_code == 200


def test_without_tokens_each_address_has_its_own_bucket(tmp_path: Path) -> None:
    running = Server(tmp_path / "data", "--rate-limit", str(RATE))
    try:
        clients = [httpx.Client(base_url=running.url, timeout=30,
                                transport=httpx.HTTPTransport(local_address=address))
                   for address in ("127.0.0.1", "127.0.0.3")]
        try:
            time.sleep(1.5)
            first = [a.status_code for a in burst(clients[0], "/scenes", 3 * RATE)]
            assert 429 in first
            assert clients[1].get("/scenes").status_code == 200
        finally:
            for client in clients:
                client.close()
    finally:
        running.stop()


@pytest.fixture(scope="module")
def shared(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Server, str]]:
    directory = tmp_path_factory.mktemp("fair")
    tokens = directory / "tokens"
    tokens.write_text(f"{FIRST} write\n{SECOND} read\n")
    tokens.chmod(0o600)
    running = Server(directory / "data", "--token-file", str(tokens))
    stored = httpx.post(running.url + "/scenes", json=SCENE, headers={"Authorization": f"Bearer {FIRST}"},
                        timeout=60)
    assert stored.status_code == 201
    yield running, stored.json()["id"]
    running.stop()


def test_one_clients_slow_goals_do_not_starve_another(shared: tuple[Server, str]) -> None:
    """The first client sends 44 slow goals at once (more than the 40 threads the routes run in, eleven
    times the sandbox's four slots); the second client's quick goals are still answered, each within
    about two slow goals' time, never 503.

    A slow goal's time is measured in the flood itself, on the same busy machine: the first four slow
    goals start at once, so the fourth to end took one goal's run with four running.  A quick goal waits
    for at most one of the running goals to end; queued behind the flood (first come, first served) it
    would wait for ten of them, or get 503."""
    server, stored = shared

    def ask(token: str, goal: str) -> tuple[int, float]:
        started = time.monotonic()
        response = httpx.post(server.url + "/ask", json={"query": goal, "scene": stored},
                              headers={"Authorization": f"Bearer {token}"}, timeout=60)
        return response.status_code, time.monotonic() - started

    assert ask(FIRST, SLOW_GOAL)[0] == 422                    # warm: the sandbox's workers exist
    with ThreadPoolExecutor(max_workers=45) as pool:
        flood = [pool.submit(ask, FIRST, SLOW_GOAL) for _ in range(44)]
        time.sleep(1.0)
        quick = [ask(SECOND, "is_categorized(O, stool)") for _ in range(3)]
        slow = [future.result(timeout=120) for future in flood]
    assert {status for status, _ in slow} <= {422, 503}      # inference limit, or busy after waiting
    one_goal = sorted(seconds for _, seconds in slow)[3]     # the first four ran at once
    assert all(status == 200 for status, _ in quick), quick
    assert max(seconds for _, seconds in quick) < 2 * one_goal + 1.0, (quick, one_goal)
