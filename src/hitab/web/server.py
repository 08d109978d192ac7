"""The trainer's server: the FastAPI application around a ``Trainer``, behind a ``Guard``.

``create_app(trainer)`` is the application: the page and its assets (native ES
modules, no build step) at ``/``, reads (library, an HFA's diagram, examples,
rules; ``hitab.web.views``) under ``/api``, and the WebSocket at ``/ws``
(``hitab.web.protocol``). The rooms it is made of:

- ``hitab.web.trainer``: ``Trainer``, the session stepped live, shown to every
  page, driven by one;
- ``hitab.web.views``: the JSON documents the page reads;
- ``hitab.web.guard``: ``Guard``, the ASGI layer checking token, host and origin;
- ``hitab.web.testing``: ``ServerThread``, Uvicorn on a background thread.

Their public names are importable from here too.
"""

from __future__ import annotations

import contextlib
from collections.abc import AsyncIterator, Callable, Iterable
from importlib import resources
from pathlib import Path
from typing import Any, TypeVar

from fastapi import FastAPI, HTTPException, Query, WebSocket, WebSocketDisconnect
from fastapi.responses import FileResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles

from hitab.errors import HitabError
from hitab.web.guard import Guard, is_loopback, loopback_hosts
from hitab.web.testing import ServerThread
from hitab.web.trainer import Trainer

__all__ = ["Guard", "ServerThread", "Trainer", "create_app", "is_loopback", "loopback_hosts"]

T = TypeVar("T")


def static_dir() -> Path:
    return Path(str(resources.files("hitab.web") / "static"))


def create_app(trainer: Trainer, *, token: str | None = None, hosts: Iterable[str] | None = None) -> Guard:
    """The trainer's ASGI application (FastAPI behind a ``Guard``)."""

    @contextlib.asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        await trainer.start()
        try:
            yield
        finally:
            await trainer.stop()

    app = FastAPI(title="hitab trainer", lifespan=lifespan, docs_url=None, redoc_url=None, openapi_url=None)
    here = static_dir()

    @app.get("/", include_in_schema=False)
    async def index() -> FileResponse:
        return FileResponse(here / "index.html", headers={"cache-control": "no-store"})

    app.mount("/static", StaticFiles(directory=here), name="static")

    async def read(fn: Callable[..., T], *args: Any) -> T:
        try:
            return await trainer.call(fn, *args)
        except (HitabError, ValueError, KeyError) as e:
            raise HTTPException(status_code=404, detail=str(e).strip("'\"")) from None

    @app.get("/api/info")
    async def info() -> JSONResponse:
        return JSONResponse(await read(trainer.info))

    @app.get("/api/library")
    async def library() -> JSONResponse:
        return JSONResponse(await read(trainer.library_doc))

    @app.get("/api/hfa/{name}")
    async def hfa(name: str) -> JSONResponse:
        return JSONResponse(await read(trainer.hfa_doc, name))

    @app.get("/api/examples")
    async def examples(hfa: str | None = None, state: str | None = None,
                       limit: int = Query(500, ge=1, le=5000)) -> JSONResponse:
        return JSONResponse(await read(trainer.examples_doc, hfa, state or None, limit))

    @app.get("/api/rules")
    async def rules(state: str, hfa: str | None = None) -> JSONResponse:
        return JSONResponse(await read(trainer.rules_doc, hfa, state))

    @app.get("/api/env-frame")
    async def env_frame() -> Response:
        png = await read(trainer.env_frame_png)
        return Response(png, media_type="image/png", headers={"cache-control": "no-store"})

    @app.get("/api/why")
    async def why() -> JSONResponse:
        return JSONResponse(await read(trainer.why_doc))

    @app.get("/api/team")
    async def team() -> JSONResponse:
        return JSONResponse(await read(trainer.team_doc))

    @app.get("/favicon.ico", include_in_schema=False)
    async def favicon() -> Response:
        return FileResponse(here / "favicon.svg", media_type="image/svg+xml")

    @app.websocket("/ws")
    async def ws(websocket: WebSocket) -> None:
        await websocket.accept()
        page = trainer.connect(websocket)
        try:
            while True:
                msg = await websocket.receive()
                if msg["type"] == "websocket.disconnect":
                    break
                raw = msg.get("text")
                if raw is None:
                    raw = msg.get("bytes") or b""
                await trainer.handle(page, raw)
        except WebSocketDisconnect:
            pass
        finally:
            trainer.disconnect(page)

    return Guard(app, token=token, hosts=hosts)
