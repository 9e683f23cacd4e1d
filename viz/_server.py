"""A Meshcat server bound to the loopback interface only.

``python -m brachio.viz._server`` runs meshcat's own ZMQ–WebSocket bridge, as the
``meshcat-server`` command does, except that its web server listens on 127.0.0.1
instead of every interface (meshcat 0.3's bridge binds ZMQ to 127.0.0.1 but its
HTTP and WebSocket port to all addresses). It prints ``zmq_url=...`` and
``web_url=...`` on two lines, as ``meshcat-server`` does, then serves until killed.
"""

from __future__ import annotations

import tornado.web
from meshcat.servers import zmqserver

HOST = "127.0.0.1"
"""The only address the server listens on."""


class _LoopbackApplication(tornado.web.Application):
    """A tornado application whose ``listen`` always binds :data:`HOST`."""

    def listen(self, port: int, address: str | None = None, **kwargs):  # noqa: D102
        return super().listen(port, address=HOST, **kwargs)


class LoopbackBridge(zmqserver.ZMQWebSocketBridge):
    """Meshcat's ZMQ–WebSocket bridge with its web server on :data:`HOST` only."""

    def make_app(self) -> tornado.web.Application:
        return _LoopbackApplication(
            [
                (
                    r"/static/(.*)",
                    zmqserver.StaticFileHandlerNoCache,
                    {"path": zmqserver.VIEWER_ROOT, "default_filename": zmqserver.VIEWER_HTML},
                ),
                (r"/", zmqserver.WebSocketHandler, {"bridge": self}),
            ]
        )


    def wait_for_websockets(self) -> None:
        """Answer a client's ``wait`` once a browser has the page open.

        meshcat 0.3 answers on the raw ZMQ socket from an ioloop callback; the
        ZMQStream wrapping that socket then does not see the socket ready again, and
        the answer (and the client's next request) waited until another event woke the
        stream: ``--viz`` hung at "waiting for a browser". Sending through the stream,
        as meshcat's own image replies do, flushes it.
        """
        if len(self.websocket_pool) > 0:
            self.zmq_stream.send(b"ok")
        else:
            self.ioloop.call_later(0.1, self.wait_for_websockets)


def main() -> None:
    """Start the bridge, print its URLs and serve until interrupted."""
    bridge = LoopbackBridge(host=HOST)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    main()
