"""``hitab serve``: open the web trainer on this machine (or, with a token, on a network)."""

from __future__ import annotations

import argparse
import errno
import secrets
import signal
import socket
import sys
from pathlib import Path

from hitab.cli._exit import run_command
from hitab.cli.argtypes import names_of, port, positive_float, positive_int
from hitab.errors import HitabError

__all__ = ["add_commands", "check_bind", "cmd_serve", "main"]

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765
MIN_TOKEN = 8


def check_bind(host: str, token: str | None) -> None:
    """Refuse to serve beyond this machine without a token (anyone who reaches the port could drive)."""
    from hitab.web.server import is_loopback

    if is_loopback(host):
        return
    if not token:
        raise HitabError(
            f"--host {host} is not a loopback address: anyone who can reach it could drive the trainer. "
            f"Give a token too, e.g. --token {secrets.token_urlsafe(12)} (the page's address will carry it), "
            f"or serve on {DEFAULT_HOST}"
        )
    if len(token) < MIN_TOKEN:
        raise HitabError(f"the --token must have at least {MIN_TOKEN} characters. Got {len(token)}.")


def _address(host: str, port: int, token: str | None) -> str:
    shown = f"[{host}]" if ":" in host else host
    if host in ("0.0.0.0", "::"):
        shown = "THIS-MACHINE"
    return f"http://{shown}:{port}/" + (f"?token={token}" if token else "")


def bind(host: str, port: int) -> socket.socket:
    """A listening socket on ``host``:``port``, or a HitabError saying why not (before anything else is done)."""
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except socket.gaierror as e:
        raise HitabError(f"--host {host}: not an address of this machine ({e.strerror})") from None
    family, kind, proto, _, addr = infos[0]
    sock = socket.socket(family, kind, proto)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        if family == socket.AF_INET6:
            sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 1)
        sock.bind(addr)
        sock.listen(128)
    except OSError as e:
        sock.close()
        if e.errno == errno.EADDRINUSE:
            raise HitabError(f"port {port} on {host} is already in use (another hitab serve?); stop that program "
                             f"or choose another port with --port") from None
        if e.errno == errno.EACCES:
            raise HitabError(f"port {port} on {host} may not be used by this user (ports below 1024 need "
                             f"privileges); choose another with --port") from None
        if e.errno == errno.EADDRNOTAVAIL:
            raise HitabError(f"--host {host} is not an address of this machine") from None
        raise HitabError(f"cannot serve on {host}:{port} ({e.strerror or e})") from None
    return sock


def cmd_serve(args: argparse.Namespace) -> int:
    import uvicorn

    from hitab.store.inuse import claim
    from hitab.web.launch import DEFAULT_SCENARIO, default_project_path, open_trainer
    from hitab.web.protocol import TRANSPORT_MAX_BYTES
    from hitab.web.server import create_app, is_loopback, loopback_hosts

    # Everything that can be refused is refused before anything is created or printed.
    check_bind(args.host, args.token)
    if args.env is not None:
        if args.scenario is not None:
            raise HitabError("give --env or --scenario, not both")
        if ":" not in args.env:
            raise HitabError(f"--env takes gymnasium:ID or pettingzoo:MODULE "
                             f"(e.g. gymnasium:MountainCar-v0). Got {args.env!r}.")
        args.scenario = args.env
    sock = bind(args.host, args.port)
    name = (args.scenario or DEFAULT_SCENARIO) + (f"-{args.hierarchy}" if args.hierarchy else "")
    path = Path(args.project) if args.project else default_project_path(name)
    try:
        held = claim(path, f"hitab serve (port {args.port})", lasting=True)
        try:
            trainer = open_trainer(path, scenario=args.scenario, agents=args.agents, seed=args.seed, tps=args.speed,
                                   hierarchy=args.hierarchy)
        except BaseException:
            held.release()
            raise
    except BaseException:
        sock.close()
        raise
    hosts = loopback_hosts(args.port) if is_loopback(args.host) else None
    app = create_app(trainer, token=args.token, hosts=hosts)
    url = _address(args.host, args.port, args.token)
    info = trainer.info()
    print(f"hitab trainer: scenario {info['scenario']}, project {Path(info['project']).resolve()}")
    print(f"open {url}  (Ctrl+C to stop)", flush=True)
    if trainer.opening:  # a project whose whole task is taught opens testing it
        print(trainer.opening, flush=True)
    # C4.5's (and OC1's) compiled code gets ready while the person starts demonstrating (a new install compiles it once).
    import threading

    from hitab.learn import c45, oc1

    def warm_up() -> None:
        c45.warm_up()
        oc1.warm_up()  # OC1 is one choice away on the page: its compiled code too

    threading.Thread(target=warm_up, name="hitab-warm-up", daemon=True).start()
    if args.open and is_loopback(args.host):
        import webbrowser

        webbrowser.open(url)
    config = uvicorn.Config(app, host=args.host, port=args.port, log_level="warning", ws_max_size=TRANSPORT_MAX_BYTES,
                            ws_ping_interval=20.0)
    server = uvicorn.Server(config)
    try:
        server.run(sockets=[sock])
    finally:
        sock.close()
        trainer.session.close()
        held.release()
    # The server stops only on a signal. Ctrl+C usually comes back as KeyboardInterrupt (exit 130); when
    # uvicorn's shutdown swallowed it (a race in asyncio's handling of the re-raised signal), exit as it would.
    return 130 if signal.SIGINT in getattr(server, "_captured_signals", ()) else 0


def add_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``serve`` to the ``hitab`` command."""
    s = sub.add_parser(
        "serve", help="open the web trainer: watch, drive, train, test, correct and save behaviours",
        description="Serve the web trainer for a project. Without a project it creates ./hitab-SCENARIO.hitab "
        "from the scenario's built-in library; the scenario's lessons are offered as ready new HFAs.",
    )
    s.add_argument("project", nargs="?", help="project file (default: ./hitab-SCENARIO.hitab, created if missing)")
    s.add_argument("--scenario", type=names_of("scenario", _scenario_names), help="servo (default), patrol, line, … (default: the project's own)")
    s.add_argument("--env", help="teach on an environment: gymnasium:ID (e.g. gymnasium:MountainCar-v0) or "
                   "pettingzoo:MODULE (e.g. pettingzoo:mpe2.simple_spread_v3); the page shows its own frames")
    s.add_argument("--host", default=DEFAULT_HOST, help=f"address to bind (default {DEFAULT_HOST}: this machine only)")
    s.add_argument("--port", type=port, default=DEFAULT_PORT, help=f"port (default {DEFAULT_PORT})")
    s.add_argument("--token", help="required when --host is not a loopback address; every request must carry it")
    s.add_argument("--hierarchy", choices=["L1", "L2", "L3", "L4"],
                   help="swarm-forage: the published configuration (default L1: 50 foragers; L4: 3,125)")
    s.add_argument("--agents", type=positive_int, default=1, help="run this many copies of the scenario's world side by side")
    s.add_argument("--seed", type=int, default=0, help="seed of the first episode")
    s.add_argument("--speed", type=positive_float, default=10.0, help="ticks per second to start with (default 10)")
    s.add_argument("--open", action="store_true", help="open the page in the default browser")
    s.set_defaults(fn=cmd_serve)


def _scenario_names() -> list[str]:
    from hitab.web.launch import scenario_names

    return scenario_names()


def main(argv: list[str] | None = None) -> int:
    """``python -m hitab.web``: the ``serve`` command on its own."""
    p = argparse.ArgumentParser(prog="python -m hitab.web")
    sub = p.add_subparsers(dest="command")
    add_commands(sub)
    args = p.parse_args(["serve", *(sys.argv[1:] if argv is None else argv)])
    return run_command(args.fn, args)
