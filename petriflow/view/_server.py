"""The HTTP side of the view: a Starlette app over a :class:`Session`, served by uvicorn.

The page (``static/``: plain HTML, JavaScript and CSS, no build step) asks the JSON API
below and follows the live run on a server-sent event stream.  Every error of petriflow
(an unknown node, a parameter of the wrong type, a file that is no graph) answers
``{"error": message}`` with status 400; anything else answers status 500 with a one-line
message, and its traceback goes to the server's stderr, never to the page.

=====================  ==============================================================
``GET /``              the page
``GET /api/graph``     the graph: nodes, ports, contracts, parameters, connections, SVG
``GET /api/net``       ``?element=k``: the compiled net of one node or connection (SVG)
``POST /api/open``     ``{"path": file}``: view another graph file
``POST /api/check``    ``{"property", "prune", "timeout"}``: check; a violation's trace
``POST /api/result``   the text of ``petriflow check --json``: step through its trace
``GET /api/proof/net`` ``?step=i``: the net in the marking after ``i`` steps (SVG)
``POST /api/run/X``    X = ``start``, ``pause``, ``step``, ``stop``
``POST /api/param``    ``{"node", "name", "value"}``: ``Runtime.set_param``
``GET /api/tap``       ``?connection=c``: its last messages
``GET /api/events``    the live run's captures, as server-sent events
=====================  ==============================================================
"""

from __future__ import annotations

import asyncio
import json
import socket
import sys
import threading
import traceback
from collections.abc import AsyncIterator, Awaitable, Callable
from importlib import resources
from typing import Any

from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.exceptions import HTTPException
from starlette.requests import Request
from starlette.responses import HTMLResponse, JSONResponse, Response, StreamingResponse
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles

from petriflow.errors import PetriflowError
from petriflow.view._session import Session
from petriflow.view._state import subnet

__all__ = ["ViewServer", "make_app"]

#: Seconds between two captures sent on the event stream.
EVENT_PERIOD = 0.2


def _svg(drawing: Any) -> str:
    svg: bytes = drawing.pipe(format="svg")
    return svg.decode("utf-8")


def _graph_svg(session: Session) -> str:
    from petriflow.graph.render import render

    return _svg(render(session.graph))


def _net_svg(net: Any, marking: Any = None) -> str:
    from petriflow.nets.render import render

    return _svg(render(net, marking=marking, highlight_enabled=marking is not None))


class _Holder:
    """The session the app serves; ``open`` replaces it (the old one is closed)."""

    def __init__(self, session: Session) -> None:
        self.session = session
        self.closing = threading.Event()


def _json_error(message: str, status: int = 400) -> JSONResponse:
    return JSONResponse({"error": message}, status_code=status)


Handler = Callable[[Request], Awaitable[Response]]


def _guard(handler: Handler) -> Handler:
    """``handler`` with petriflow's errors as JSON, and no traceback reaching the page."""

    async def guarded(request: Request) -> Response:
        try:
            return await handler(request)
        except PetriflowError as error:
            notes = "".join(f" ({note})" for note in getattr(error, "__notes__", ()))
            return _json_error(f"{error}{notes}")
        except OSError as error:  # a file to open that cannot be read
            return _json_error(f"{error.strerror or error}: {error.filename or ''}".strip())
        except Exception as error:
            print(f"petriflow view: internal error on {request.url.path}:", file=sys.stderr)
            traceback.print_exc(file=sys.stderr)
            return _json_error(f"internal error of petriflow ({type(error).__name__}: "
                               f"{error}); the server's output has the traceback", 500)
    return guarded


async def _body(request: Request) -> dict[str, Any]:
    try:
        body = await request.json()
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise PetriflowError(f"{request.url.path} takes a JSON object as its body") from None
    if not isinstance(body, dict):
        raise PetriflowError(f"{request.url.path} takes a JSON object, got {body!r:.60}")
    return body


def _text(body: dict[str, Any], key: str, default: str | None = None) -> str:
    value = body.get(key, default)
    if not isinstance(value, str):
        raise PetriflowError(f"field {key!r} must be a string, got {value!r:.60}")
    return value


def make_app(session: Session) -> Starlette:
    """The Starlette app that serves ``session`` (the page, its API and event stream).

    >>> import json, urllib.error, urllib.request
    >>> server = ViewServer(Session("examples/figure_3_17.py"))
    >>> server.start()
    >>> try:
    ...     urllib.request.urlopen(server.url + "api/net?element=nowhere")
    ... except urllib.error.HTTPError as answer:
    ...     print(answer.code, json.load(answer)["error"][:53])
    400 net 'figure_3_17' has no node or connection 'nowhere'
    >>> server.stop()
    """
    holder = _Holder(session)
    static = resources.files("petriflow.view") / "static"

    async def index(request: Request) -> Response:
        return HTMLResponse((static / "index.html").read_text(encoding="utf-8"))

    async def graph(request: Request) -> Response:
        s = holder.session
        svg = await run_in_threadpool(_graph_svg, s)
        return JSONResponse({"model": s.model(), "svg": svg})

    async def net(request: Request) -> Response:
        s = holder.session
        element = request.query_params.get("element", "")
        part = subnet(s.net(s.prune), element)
        return JSONResponse({"element": element, "svg": await run_in_threadpool(_net_svg, part)})

    async def open_file(request: Request) -> Response:
        body = await _body(request)
        path = _text(body, "path")
        fresh = await run_in_threadpool(Session, path, None, holder.session.prune)
        old, holder.session = holder.session, fresh
        await run_in_threadpool(old.close)
        return JSONResponse({"file": fresh.path})

    async def check(request: Request) -> Response:
        body = await _body(request)
        prop = _text(body, "property", "deadlock")
        prune_text = _text(body, "prune", ",".join(holder.session.prune))
        prune = [k.strip() for k in prune_text.split(",") if k.strip()]
        timeout = body.get("timeout", 20)
        if not isinstance(timeout, int | float) or isinstance(timeout, bool):
            raise PetriflowError(f"field 'timeout' must be seconds (a number), got {timeout!r}")
        answer = await run_in_threadpool(holder.session.check, prop, prune, float(timeout))
        return JSONResponse(answer)

    async def result(request: Request) -> Response:
        text = (await request.body()).decode("utf-8", errors="replace")
        return JSONResponse(await run_in_threadpool(holder.session.open_result, text))

    async def proof_net(request: Request) -> Response:
        raw = request.query_params.get("step", "0")
        if not raw.isdigit():
            raise PetriflowError(f"step {raw!r} is no step number; give 0, 1, 2 ...")
        net, marking = holder.session.proof_marking(int(raw))
        return JSONResponse({"step": int(raw),
                             "svg": await run_in_threadpool(_net_svg, net, marking)})

    async def run_command(request: Request) -> Response:
        live = holder.session.live
        command = request.path_params["command"]
        actions = {"start": live.start, "pause": live.pause, "step": live.step,
                   "stop": live.stop}
        if command not in actions:
            raise PetriflowError(f"run command {command!r} is unknown; use one of: "
                                 f"{', '.join(actions)}")
        capture = await run_in_threadpool(actions[command])
        return JSONResponse({"state": capture.state, **capture.data})

    async def param(request: Request) -> Response:
        body = await _body(request)
        node, name = _text(body, "node"), _text(body, "name")
        if "value" not in body:
            raise PetriflowError("field 'value' is missing: give the parameter's new value")
        value = await run_in_threadpool(holder.session.live.set_param, node, name,
                                        body["value"])
        return JSONResponse({"node": node, "name": name, "value": value})

    async def tap(request: Request) -> Response:
        connection = request.query_params.get("connection", "")
        return JSONResponse(await run_in_threadpool(holder.session.live.tap, connection))

    async def events(request: Request) -> Response:
        async def stream() -> AsyncIterator[str]:
            while not holder.closing.is_set() and not await request.is_disconnected():
                capture = holder.session.live.capture
                payload = json.dumps({"state": capture.state, **capture.data}, default=str)
                yield f"data: {payload}\n\n"
                await asyncio.sleep(EVENT_PERIOD)
        return StreamingResponse(stream(), media_type="text/event-stream",
                                 headers={"Cache-Control": "no-cache"})

    routes = [
        Route("/", index),
        Route("/api/graph", _guard(graph)),
        Route("/api/net", _guard(net)),
        Route("/api/open", _guard(open_file), methods=["POST"]),
        Route("/api/check", _guard(check), methods=["POST"]),
        Route("/api/result", _guard(result), methods=["POST"]),
        Route("/api/proof/net", _guard(proof_net)),
        Route("/api/run/{command}", _guard(run_command), methods=["POST"]),
        Route("/api/param", _guard(param), methods=["POST"]),
        Route("/api/tap", _guard(tap)),
        Route("/api/events", events),
        Mount("/static", StaticFiles(directory=str(static)), name="static"),
    ]
    async def http_error(request: Request, error: Exception) -> Response:
        # an unknown address or method: JSON as every other answer of the API
        status = getattr(error, "status_code", 500)
        detail = getattr(error, "detail", "")
        return _json_error(f"{request.method} {request.url.path}: {detail}", status)

    app = Starlette(routes=routes, exception_handlers={HTTPException: http_error})
    app.state.holder = holder
    return app


class ViewServer:
    """The view of ``session`` served on ``host:port`` (port 0: a free one).

    The socket is bound when the server is made, so :attr:`url` is known at once and a
    port in use is refused then.  :meth:`serve` runs until Ctrl-C (the command);
    :meth:`start` and :meth:`stop` run it on a thread (tests, notebooks).  Stopping ends
    the event streams, the live run and its thread, and closes the socket.
    """

    def __init__(self, session: Session, host: str = "127.0.0.1", port: int = 0) -> None:
        import uvicorn

        self.app = make_app(session)
        self._holder: _Holder = self.app.state.holder
        family = socket.AF_INET6 if ":" in host else socket.AF_INET
        self._socket = socket.socket(family, socket.SOCK_STREAM)
        self._socket.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self._socket.bind((host, port))
            # listening at once: a browser opened on the printed URL waits for the server
            # instead of being refused
            self._socket.listen(128)
        except OSError as error:
            self._socket.close()
            raise PetriflowError(f"cannot listen on {host}:{port}: {error.strerror}; choose "
                                 f"another --port (0: any free one)") from None
        self.host, self.port = host, self._socket.getsockname()[1]
        holder = self._holder

        class Server(uvicorn.Server):
            def handle_exit(self, sig: int, frame: Any) -> None:
                holder.closing.set()  # the event streams end, so shutting down is quick
                super().handle_exit(sig, frame)

        config = uvicorn.Config(self.app, log_level="warning", lifespan="off",
                                timeout_graceful_shutdown=2)
        self._server = Server(config)
        self._thread: threading.Thread | None = None

    @property
    def url(self) -> str:
        """Where the page is."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}/"

    @property
    def session(self) -> Session:
        """The session served now (``/api/open`` replaces it)."""
        return self._holder.session

    def serve(self) -> None:
        """Serve until Ctrl-C (or :meth:`stop`), then shut everything down."""
        try:
            self._server.run(sockets=[self._socket])
        finally:
            self._close()

    def start(self) -> None:
        """Serve on a thread of its own; returns once the server accepts connections."""
        self._thread = threading.Thread(target=self.serve, name="petriflow-view", daemon=True)
        self._thread.start()
        while not self._server.started and self._thread.is_alive():
            self._thread.join(0.02)
        if not self._server.started:
            raise PetriflowError(f"the view server on {self.url} did not start")

    def stop(self) -> None:
        """Shut the server down and wait for it."""
        self._holder.closing.set()
        self._server.should_exit = True
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        else:
            self._close()

    def _close(self) -> None:
        self._holder.closing.set()
        self._holder.session.close()
        self._socket.close()
