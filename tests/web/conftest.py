"""Fixtures of the web trainer's tests: a trainer over a fresh project, served for real when a test needs it."""

from __future__ import annotations

import contextlib
import shutil
import socket
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from hitab.web.launch import open_trainer
from hitab.web.server import ServerThread, Trainer, create_app, loopback_hosts

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
    "--disable-component-update", "--disable-sync",
]
ARTIFACTS = Path(__file__).resolve().parents[2] / "test-artifacts" / "web"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def ruled_project(path: Path, name: str, **options: Any) -> Path:
    """A project of scenario ``name`` as ``hitab demo`` leaves it: the scenario (and ``options``) remembered,
    every lesson's HFA in the library with the scenario's own rules as its transitions (made in a second,
    where teaching takes minutes)."""
    from hitab.scenarios import scenario
    from hitab.teach.projectlib import ruled_project as made

    return made(path, scenario(name, **options))


@pytest.fixture
def taught(tmp_path: Path) -> Callable[..., Path]:
    """``taught(scenario, **options)``: a project with the whole task taught, as ``hitab demo`` leaves one."""

    def make(name: str, **options: Any) -> Path:
        suffix = "".join(f"-{v}" for v in options.values())
        return ruled_project(tmp_path / f"{name}{suffix}.hitab", name, **options)

    return make


@pytest.fixture
def port() -> int:
    """A free port on 127.0.0.1."""
    return free_port()


@pytest.fixture
def make_trainer(tmp_path: Path) -> Iterator[Callable[..., Trainer]]:
    """``make_trainer(scenario="servo", **options)``: a trainer over a new project in ``tmp_path``."""
    made: list[Trainer] = []

    def make(scenario: str = "servo", **kw: Any) -> Trainer:
        t = open_trainer(kw.pop("project", None), scenario=scenario, folder=tmp_path, **kw)
        made.append(t)
        return t

    yield make
    for t in made:
        t.session.close()


@pytest.fixture
def serve(make_trainer: Callable[..., Trainer]) -> Iterator[Callable[..., tuple[Trainer, str]]]:
    """``serve(scenario, **options)``: a trainer served by uvicorn on 127.0.0.1; returns it and its address."""
    servers: list[ServerThread] = []

    def start(scenario: str = "servo", *, token: str | None = None, **kw: Any) -> tuple[Trainer, str]:
        trainer = make_trainer(scenario, **kw)
        port = free_port()
        # As hitab serve does on loopback: only requests naming this machine get in.
        server = ServerThread(create_app(trainer, token=token, hosts=loopback_hosts(port)), port=port)
        url = server.__enter__()
        servers.append(server)
        return trainer, url

    yield start
    for s in servers:
        s.__exit__(None, None, None)


@pytest.fixture
def browser() -> Iterator[Any]:
    """Debian's Chromium, headless, driven by Playwright."""
    if shutil.which(CHROMIUM) is None:
        pytest.skip(f"browser tests need Chromium at {CHROMIUM} (apt-get install chromium)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        try:
            yield b
        finally:
            b.close()


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Any:
    report = yield
    if report.when == "call":
        item.stash[_FAILED] = report.failed
    return report


_FAILED = pytest.StashKey[bool]()


@pytest.fixture
def page(browser: Any, artifacts: Path, request: pytest.FixtureRequest) -> Iterator[Any]:
    """A page 1400 x 1000; page errors fail the test; a failing test leaves a screenshot and the page's log."""
    pg = browser.new_page(viewport={"width": 1400, "height": 1000})
    errors: list[str] = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    yield pg
    if request.node.stash.get(_FAILED, False):
        name = request.node.name
        with contextlib.suppress(Exception):
            pg.screenshot(path=str(artifacts / f"FAILED-{name}.png"))
            (artifacts / f"FAILED-{name}.log").write_text(pg.locator("#log").inner_text())
    pg.close()
    assert errors == [], f"the page raised: {errors}"


@pytest.fixture
def artifacts() -> Path:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    return ARTIFACTS
