"""``/`` (the single-page web UI in server/static) and ``/health``."""

from __future__ import annotations

from pathlib import Path

from fastapi import APIRouter
from fastapi.responses import FileResponse
from qsn3d.server.routes import Service
from qsn3d.server.schemas import Health

STATIC = Path(__file__).resolve().parent.parent / "static"   # index.html, app.js, style.css
# Every part is in every installation; the field stays so that clients that read it keep working.
AVAILABLE = {"narrative": True, "reasoning": True, "perception": True}

router = APIRouter()


@router.get("/health", response_model=Health, tags=["service"])
def health(service: Service) -> Health:
    report = service.store.report
    return Health(scenes=len(service.store), loaded_in_seconds=round(report.seconds, 4), dropped=report.dropped,
                  available=AVAILABLE)


@router.get("/", include_in_schema=False)
def page() -> FileResponse:
    """The single-page web UI (plain HTML and JavaScript in server/static)."""
    return FileResponse(STATIC / "index.html")
