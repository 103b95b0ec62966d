"""``kinskel view``'s local web server: the page, three.js, the opened file's folder, and the
rig and save calls, for one user on this machine.

Bound to 127.0.0.1. Every request needs the access token (``?token=`` on the first page,
then a same-site cookie); without it: 403. Only files inside the opened file's folder are
served (``..``, absolute paths and symlinks leading out: 404). Request bodies are limited to
:data:`MAX_BODY` bytes. A bad request gets a JSON ``{"error": ...}`` and the server keeps
serving. The input file is never written: "save" refuses its path.
"""
from __future__ import annotations

import json
import secrets
import threading
from http import HTTPStatus
from http.cookies import SimpleCookie
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import parse_qs, unquote, urlparse

#: Largest request body accepted (bytes).
MAX_BODY = 8 << 20
STATIC = Path(__file__).resolve().parent
_TYPES = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8",
          ".json": "application/json", ".txt": "text/plain; charset=utf-8"}


class ViewerState:
    """The opened file and the scene the page shows (the file as opened, or re-rigged)."""

    def __init__(self, path):
        self.path = Path(path).resolve()
        self.folder = self.path.parent
        self.lock = threading.Lock()
        self.stage = None
        self._open()

    def _open(self):
        from ..usd.output import stage_to_write

        # in memory, a layer over the input (which is never written): "save" writes it
        # flattened, or as that layer
        self.stage = stage_to_write(self.path, self.path.with_suffix(".view.usda"), layer=True)

    def scene(self):
        from ..usd.scene import scene_of

        with self.lock:
            return scene_of(self.stage)

    def rig(self, markers):
        """Rig the opened file again with these markers (world space), which become its
        marker prims; the new scene."""
        from ..api import rig
        from ..usd.asset import move_markers

        with self.lock:
            self._open()
            if markers:
                default = self.stage.GetDefaultPrim()
                parent = default.GetPath() if default else "/"
                move_markers(self.stage, markers, parent)
            result = rig(self.stage)
        return {"warnings": result.warnings, **self.scene()}

    def propose(self, markers):
        """The markers with the missing ones of the 19 standard joints proposed from the mesh."""
        from ..proposing import propose_markers

        with self.lock:
            found = propose_markers(self.stage, markers=markers or None)
        return {"markers": {n: p.tolist() for n, p in zip(found.names, found.positions)},
                "sources": dict(zip(found.names, found.sources))}

    def motions(self):
        """BVH files in the opened file's folder (and below it)."""
        return sorted(str(p.relative_to(self.folder)) for p in self.folder.rglob("*.bvh")
                      if self.folder in p.resolve().parents)

    def retarget(self, name, text=None):
        """Put a BVH from the folder (or uploaded as ``text``) on the rig the page shows."""
        from ..animation import retarget
        from ..motion.bvh import parse_bvh

        with self.lock:
            if text is not None:
                motion = parse_bvh(text, name=name or "upload.bvh")
            else:
                file = (self.folder / name).resolve()
                if self.folder not in file.parents or not file.is_file():
                    raise ValueError(f"{name!r} is not a file in the opened file's folder")
                motion = str(file)
            result = retarget(self.stage, motion)
        return {"warnings": result.warnings, **self.scene()}

    def save(self, name, layer=False):
        """Write what the page shows to ``name`` in the opened file's folder: the whole
        scene, or with ``layer`` only what the page changed, over the opened file (which it
        sublayers)."""
        from ..usd.output import check_output_path, save_layer

        target = (self.folder / name).resolve()
        if target.parent != self.folder:
            raise ValueError(f"{name!r}: save into the opened file's folder, by a plain name")
        if target == self.path:
            raise ValueError(f"{name!r} is the opened file: choose another name")
        check_output_path(target, inputs=[self.path])
        with self.lock:
            if layer:  # a copy, so that the page's stage is not recomposed
                from ..usd.output import layer_copy

                copy = layer_copy(self.stage.GetRootLayer())
                copy.subLayerPaths[0] = "./" + self.path.name
                save_layer(copy, target)
            else:
                save_layer(self.stage.Flatten(), target)
        return {"saved": str(target)}


def packed(value):
    """An array as the page reads it (``json.dumps`` calls this for what it cannot write):
    its little-endian float32 or uint32 bytes in base64, and its shape. A scan's points,
    triangles and weights as JSON lists were 39 MB at 214k vertices and took 1.0 s to write;
    packed, 4 bytes and a third per value."""
    import base64

    import numpy as np

    if not isinstance(value, np.ndarray):
        raise TypeError(f"cannot send a {type(value).__name__}")
    kind = "u4" if value.dtype.kind in "iub" else "f4"
    data = np.ascontiguousarray(value, dtype="<" + kind).tobytes()
    return {"packed": kind, "shape": list(value.shape), "data": base64.b64encode(data).decode()}


def make_server(path, port=0, token=None):
    """A server for ``path`` on 127.0.0.1 (``port`` 0: any free one). Returns
    ``(server, url)``; ``server.serve_forever()`` runs it."""
    state = ViewerState(path)
    token = token or secrets.token_urlsafe(24)

    class Handler(BaseHTTPRequestHandler):
        def log_message(self, *args):  # quiet: the command prints its own lines
            pass

        def _allowed(self, query):
            if secrets.compare_digest(query.get("token", [""])[0], token):
                return True
            cookie = SimpleCookie(self.headers.get("Cookie", ""))
            return "kinskel_token" in cookie and secrets.compare_digest(
                cookie["kinskel_token"].value, token)

        def _send(self, status, body, kind="application/json", cookie=False):
            data = body if isinstance(body, bytes) else json.dumps(body, default=packed).encode()
            self.send_response(status)
            self.send_header("Content-Type", kind)
            self.send_header("Content-Length", str(len(data)))
            self.send_header("Cache-Control", "no-store")
            if cookie:
                self.send_header("Set-Cookie", f"kinskel_token={token}; HttpOnly; SameSite=Strict; Path=/")
            self.end_headers()
            self.wfile.write(data)

        def _error(self, status, message):
            self._send(status, {"error": message})

        def do_GET(self):
            url = urlparse(self.path)
            query = parse_qs(url.query)
            if not self._allowed(query):
                return self._error(HTTPStatus.FORBIDDEN, "the access token is missing or wrong")
            route = unquote(url.path)
            if route in ("/", "/index.html"):
                page = (STATIC / "index.html").read_bytes()
                return self._send(HTTPStatus.OK, page, _TYPES[".html"], cookie=True)
            if route == "/viewer.js" or route.startswith("/three/"):
                file = (STATIC / route.lstrip("/")).resolve()
                if not file.is_file() or STATIC not in file.parents:
                    return self._error(HTTPStatus.NOT_FOUND, "no such file")
                return self._send(HTTPStatus.OK, file.read_bytes(), _TYPES.get(file.suffix, "text/plain"))
            if route == "/api/motions":
                return self._send(HTTPStatus.OK, {"motions": state.motions()})
            if route == "/api/scene":
                try:
                    return self._send(HTTPStatus.OK, {"file": state.path.name, **state.scene()})
                except Exception as error:  # noqa: BLE001 - one message, the server keeps serving
                    return self._error(HTTPStatus.UNPROCESSABLE_ENTITY, str(error))
            if route.startswith("/files/"):
                return self._file(route[len("/files/"):])
            return self._error(HTTPStatus.NOT_FOUND, "no such page")

        def _file(self, relative):
            if not relative or relative.startswith("/") or ".." in Path(relative).parts:
                return self._error(HTTPStatus.NOT_FOUND, "no such file")
            file = (state.folder / relative).resolve()  # symlinks resolved: leading out is 404
            if state.folder not in file.parents or not file.is_file():
                return self._error(HTTPStatus.NOT_FOUND, "no such file")
            return self._send(HTTPStatus.OK, file.read_bytes(), "application/octet-stream")

        def do_POST(self):
            url = urlparse(self.path)
            if not self._allowed(parse_qs(url.query)):
                return self._error(HTTPStatus.FORBIDDEN, "the access token is missing or wrong")
            length = int(self.headers.get("Content-Length") or 0)
            if length > MAX_BODY:
                return self._error(HTTPStatus.REQUEST_ENTITY_TOO_LARGE,
                                   f"requests are limited to {MAX_BODY} bytes")
            try:
                body = json.loads(self.rfile.read(length) or b"{}")
                if not isinstance(body, dict):
                    raise ValueError("expected a JSON object")
                if url.path == "/api/rig":
                    return self._send(HTTPStatus.OK, state.rig(body.get("markers") or {}))
                if url.path == "/api/save":
                    return self._send(HTTPStatus.OK, state.save(str(body.get("name", "")),
                                                                bool(body.get("layer"))))
                if url.path == "/api/propose":
                    return self._send(HTTPStatus.OK, state.propose(body.get("markers") or {}))
                if url.path == "/api/retarget":
                    return self._send(HTTPStatus.OK, state.retarget(str(body.get("name", "")),
                                                                    body.get("bvh")))
            except Exception as error:  # noqa: BLE001 - a bad request is a message, not a crash
                message = " ".join(str(error).split()) or type(error).__name__
                return self._error(HTTPStatus.BAD_REQUEST, message)
            return self._error(HTTPStatus.NOT_FOUND, "no such call")

    server = ThreadingHTTPServer(("127.0.0.1", int(port)), Handler)
    server.daemon_threads = True
    url = f"http://127.0.0.1:{server.server_address[1]}/?token={token}"
    return server, url
