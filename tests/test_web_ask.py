"""The web page's English box when a question is not understood (issue 12): it shows where the
parser stopped and the suggested questions, each a button that asks it. Chromium as in
tests/test_web_ui.py (skipped, saying so, where there is none)."""

from __future__ import annotations

from typing import Any

from tests.test_web_ui import LIVING_ROOM, browser_page, upload  # noqa: F401  (browser_page is a fixture)


def test_a_question_not_understood_shows_suggestions(browser_page: tuple[Any, Any]) -> None:  # noqa: F811
    from playwright.sync_api import expect

    page, server = browser_page
    page.goto(server.url + "/")
    upload(page, LIVING_ROOM)
    page.fill("#ask-input", "wher is the stool")
    page.click("#ask-button")
    entry = page.locator(".answer-entry").first
    expect(entry.locator(".suggestion").first).to_have_text("where is the stool?")
    assert 2 <= entry.locator(".suggestion").count() <= 3
    expect(entry).to_contain_text('cannot start with "wher"')
    entry.locator(".suggestion").first.click()       # asks the suggestion
    expect(page.locator(".answer-entry").first.locator(".english-answer")).to_contain_text("The stool is")
