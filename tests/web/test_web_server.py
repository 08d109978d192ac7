"""The trainer served for real by uvicorn on 127.0.0.1: many pages at once, the token, the bind check."""

from __future__ import annotations

import asyncio
import json
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import httpx
import pytest
import websockets
from websockets.asyncio.client import connect

from hitab.cli import main
from hitab.cli.serve import check_bind
from hitab.errors import HitabError
from hitab.web.frames import decode_frame
from hitab.web.server import Trainer

Serve = Callable[..., tuple[Trainer, str]]


def _ws(url: str) -> str:
    return url.replace("http://", "ws://") + "/ws"


async def _watch(url: str, seconds: float, drive: bool = False) -> dict[str, Any]:
    """One page: say hello, count the frames that arrive for ``seconds``."""
    async with connect(_ws(url), max_size=None) as ws:
        await ws.send(json.dumps({"cmd": "hello", "drive": drive}))
        frames, ticks = 0, []
        end = time.monotonic() + seconds
        while (left := end - time.monotonic()) > 0:
            try:
                m = await asyncio.wait_for(ws.recv(), left)
            except TimeoutError:
                break
            if isinstance(m, bytes):
                frames += 1
                ticks.append(decode_frame(m)["tick"])
        return {"frames": frames, "ticks": ticks}


async def _ping_times(url: str, n: int) -> list[float]:
    async with connect(_ws(url)) as ws:
        await ws.send(json.dumps({"cmd": "hello"}))
        out = []
        for i in range(n):
            t0 = time.perf_counter()
            await ws.send(json.dumps({"cmd": "ping", "id": i}))
            while True:
                m = await ws.recv()
                if isinstance(m, str) and json.loads(m).get("id") == i:
                    break
            out.append(time.perf_counter() - t0)
            await asyncio.sleep(0.05)
        return out


def test_twenty_pages_all_get_frames_and_the_server_stays_responsive(serve: Serve) -> None:
    trainer, url = serve("servo", tps=30)

    async def run() -> tuple[list[dict[str, Any]], list[float], list[float]]:
        pages = [asyncio.create_task(_watch(url, 3.0, drive=(i == 0))) for i in range(20)]
        await asyncio.sleep(0.8)  # every page connected and watching
        assert trainer.pages == 20
        pings = asyncio.create_task(_ping_times(url, 15))
        reads = []
        async with httpx.AsyncClient(base_url=url) as http:
            for _ in range(8):
                t0 = time.perf_counter()
                r = await http.get("/api/library")
                assert r.status_code == 200
                reads.append(time.perf_counter() - t0)
                await asyncio.sleep(0.1)
        return await asyncio.gather(*pages), await pings, reads

    seen, pings, reads = asyncio.run(run())
    counts = [s["frames"] for s in seen]
    # 30 ticks/s for 3 s: about 90 frames each; a loaded 2-core machine still gets far more than a third.
    assert min(counts) >= 30, counts
    for s in seen:
        assert s["ticks"] == sorted(s["ticks"]), "frames arrive in order"
    assert max(pings) < 0.5, pings
    assert sorted(pings)[len(pings) // 2] < 0.1, pings
    assert max(reads) < 1.0, reads
    time.sleep(0.3)
    assert trainer.pages == 0, "closed pages are forgotten"


def test_a_message_beyond_the_transport_limit_closes_only_that_page(serve: Serve) -> None:
    _, url = serve("servo")

    async def run() -> None:
        async with connect(_ws(url), max_size=None) as other:
            await other.send(json.dumps({"cmd": "hello"}))
            async with connect(_ws(url), max_size=None) as ws:
                await ws.send(json.dumps({"cmd": "hello"}))
                await ws.send("x" * (2 * 1024 * 1024))
                with pytest.raises(websockets.ConnectionClosed) as closed:
                    for _ in range(1000):
                        await ws.recv()
                assert closed.value.rcvd is not None and closed.value.rcvd.code == 1009
            await other.send(json.dumps({"cmd": "ping", "id": 1}))
            while True:
                m = await other.recv()
                if isinstance(m, str) and json.loads(m).get("id") == 1:
                    assert json.loads(m)["type"] == "pong"
                    break

    asyncio.run(run())


# ----------------------------------------------------------------------------- who may come in


def test_non_loopback_bind_without_token_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["serve", "--host", "0.0.0.0"]) == 1
    err = capsys.readouterr().err
    assert "--host 0.0.0.0 is not a loopback address" in err and "Give a token too, e.g. --token " in err
    assert main(["serve", "--host", "192.168.1.20", "--token", "short"]) == 1
    assert "the --token must have at least 8 characters. Got 5." in capsys.readouterr().err
    for host in ("127.0.0.1", "localhost", "::1", "127.0.0.2"):
        check_bind(host, None)
    check_bind("10.1.2.3", "a-long-enough-token")
    with pytest.raises(HitabError, match="not a loopback address"):
        check_bind("::", None)


def test_a_token_is_required_of_every_request(serve: Serve) -> None:
    token = "s3cret-token-123"
    _, url = serve("servo", token=token)
    with httpx.Client(base_url=url) as c:
        r = c.get("/")
        assert r.status_code == 403 and "needs its token" in r.text
        assert c.get("/api/library").status_code == 403
        assert c.get("/", params={"token": "wrong-token-000"}).text == "refused: wrong token"
        r = c.get("/", params={"token": token})
        assert r.status_code == 200 and "hitab_token_" in r.headers["set-cookie"]
        assert c.get("/api/info").status_code == 200  # the cookie carries it from now on
        assert httpx.get(url + "/api/info", headers={"Authorization": f"Bearer {token}"}).status_code == 200
        cookie = "; ".join(f"{k}={v}" for k, v in c.cookies.items())

    async def run() -> None:
        with pytest.raises(websockets.InvalidStatus):
            async with connect(_ws(url)):
                pass
        async with connect(_ws(url), additional_headers={"Cookie": cookie}) as ws:
            await ws.send(json.dumps({"cmd": "hello", "id": 1}))
            while True:
                m = await ws.recv()
                if isinstance(m, str):
                    assert json.loads(m)["type"] == "welcome"
                    break

    asyncio.run(run())


def test_other_hosts_and_origins_are_refused(serve: Serve) -> None:
    _, url = serve("servo")
    r = httpx.get(url + "/", headers={"Host": "attacker.example:8765"})
    assert r.status_code == 403 and "expected a request to this machine's loopback address" in r.text

    async def run() -> None:
        with pytest.raises(websockets.InvalidStatus):
            async with connect(_ws(url), origin="http://attacker.example"):  # type: ignore[arg-type]
                pass

    asyncio.run(run())


def test_hitab_serve_with_no_arguments_opens_servo(tmp_path: Path, port: int) -> None:
    """The README's main command: a ready scenario and library, served on 127.0.0.1, in the current folder."""
    exe = Path(sys.executable).with_name("hitab")
    proc = subprocess.Popen([str(exe), "serve", "--port", str(port)], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        assert proc.stdout is not None
        lines = [proc.stdout.readline(), proc.stdout.readline()]
        assert lines[0].startswith("hitab trainer: scenario servo, project ") and "hitab-servo.hitab" in lines[0]
        assert lines[1].strip() == f"open http://127.0.0.1:{port}/  (Ctrl+C to stop)"
        for _ in range(100):
            try:
                r = httpx.get(f"http://127.0.0.1:{port}/api/library")
                break
            except httpx.ConnectError:
                time.sleep(0.1)
        assert r.status_code == 200
        assert [t["name"] for t in r.json()["templates"]] == ["approach_ball", "servo"]
        assert httpx.get(f"http://127.0.0.1:{port}/").text.count("/static/app.js") == 1
        assert (tmp_path / "hitab-servo.hitab").exists()
    finally:
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=20) in (0, 130)
