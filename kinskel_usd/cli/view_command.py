"""``kinskel view FILE``: the file in a local web page (mesh, bones, markers, animation)."""
from __future__ import annotations


def add_parser(sub):
    parser = sub.add_parser("view", help="show a USD file in a local web page",
                            description="Serve a page on 127.0.0.1 that draws the file's mesh "
                            "skinned on the GPU, its bones, markers and animation; click to place "
                            "markers, rig again and save. The first line printed is the page's "
                            "URL with its access token. Ctrl-C stops it.")
    parser.add_argument("input", help="a .usda, .usdc, .usd or .usdz file")
    parser.add_argument("--port", type=int, default=8123, help="port (0: any free one)")
    parser.add_argument("--no-browser", action="store_true", help="do not open a browser")
    parser.set_defaults(run=run)


def run(args):
    import webbrowser
    from pathlib import Path

    from ..errors import BadInputError
    from ..viewer.server import make_server

    if not Path(args.input).is_file():
        raise BadInputError(f"{args.input}: no such file")
    try:
        server, url = make_server(args.input, port=args.port)
    except OSError as error:
        raise BadInputError(f"port {args.port}: cannot listen ({error.strerror}); try --port 0") from None
    print(f"kinskel view: {url}", flush=True)
    if not args.no_browser:
        webbrowser.open(url)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()
    return 0
