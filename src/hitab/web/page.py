"""One page connected to the trainer: its protocol state and its own sender.

Replies and events are queued in order and sent as they come; frames are
replaced by newer ones, so a slow page skips frames instead of slowing the
others, and a page that reads nothing is dropped before it holds the
server's memory.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import logging
from collections import deque
from collections.abc import Mapping
from typing import Any

from fastapi import WebSocket

from hitab.web.protocol import Peer, Phase

__all__ = ["MAX_QUEUED", "Page"]

log = logging.getLogger("hitab.web")

MAX_QUEUED = 2000
"""Messages a page may leave unread before it is dropped."""


class Page:
    """One connected page: its protocol state and its own sender (ordered messages, latest frame only)."""

    def __init__(self, ws: WebSocket, peer: Peer) -> None:
        self.ws = ws
        self.peer = peer
        self.texts: deque[str] = deque()
        self.frame: bytes | None = None
        self.wake = asyncio.Event()
        self.closed = False
        self.frames_sent = 0
        self.task = asyncio.create_task(self._sender(), name=f"hitab-page-{peer.id}")

    def send(self, message: Mapping[str, Any]) -> None:
        if self.closed:
            return
        if len(self.texts) >= MAX_QUEUED:
            # A page that reads nothing must not hold the server's memory: it gets dropped.
            log.warning("page %s is not reading its messages; closing it", self.peer.id)
            self.closed = True
            self.wake.set()
            return
        self.texts.append(json.dumps(message, allow_nan=False, default=str))
        self.wake.set()

    def send_frame(self, data: bytes) -> None:
        if self.closed or self.peer.phase is Phase.NEW:
            return
        self.frame = data
        self.wake.set()

    async def _sender(self) -> None:
        try:
            while not self.closed:
                await self.wake.wait()
                self.wake.clear()
                while self.texts and not self.closed:
                    await self.ws.send_text(self.texts.popleft())
                if self.frame is not None and not self.closed:
                    data, self.frame = self.frame, None
                    await self.ws.send_bytes(data)
                    self.frames_sent += 1
        except Exception:  # the socket went away; the receiving side notices and cleans up
            self.closed = True
        if self.closed:
            with contextlib.suppress(Exception):
                await self.ws.close(code=1008)
