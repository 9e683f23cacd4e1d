"""An in-process stand-in for a Meshcat server's window, and the standalone HTML page it writes.

A viewer with ``live=False`` sends its scene to a :class:`SceneRecorder` instead of a
server: the same commands, kept in meshcat's scene tree, with no process or socket.
:meth:`SceneRecorder.get_scene` then writes one self-contained page: meshcat's viewer
script inlined, the commands replayed synchronously, and no network address in the file.
"""

from __future__ import annotations

import base64
import re
from pathlib import Path
from typing import Any

_URL_SCHEME = re.compile(r"\b(https?|wss?|tcp)://")


class SceneRecorder:
    """In-process stand-in for a meshcat server's window: it keeps the scene tree.

    It offers what ``meshcat.Visualizer`` asks of a window (``send``, ``get_scene``),
    so the scene is built exactly as for a live viewer, with no process or socket.
    Its :meth:`get_scene` inlines meshcat's viewer script and replays the recorded
    commands synchronously, objects first and the animation last.
    """

    web_url = None

    def __init__(self) -> None:
        from meshcat.servers.tree import SceneTree

        self.tree = SceneTree()
        self.animation: bytes | None = None

    def send(self, command: Any) -> None:
        """Record one meshcat command, as a server would."""
        import umsgpack
        from meshcat.servers.tree import SceneTree, find_node

        data = command.lower()
        packed = umsgpack.packb(data)
        path = [entry for entry in data["path"].split("/") if entry]
        kind = data["type"]
        if kind == "set_animation":
            self.animation = packed
        elif kind == "delete":
            if path:
                find_node(self.tree, path[:-1]).pop(path[-1], None)
            else:
                self.tree = SceneTree()
        else:
            node = find_node(self.tree, path)
            if kind == "set_object":
                node.object, node.properties = packed, []
            elif kind == "set_transform":
                node.transform = packed
            elif kind == "set_property":
                node.properties.append(packed)

    def get_scene(self) -> str:
        """Return the scene as one self-contained HTML page that plays offline."""
        import meshcat
        from meshcat.servers.tree import walk

        blobs: list[bytes] = []
        for node in walk(self.tree):
            if node.object is not None:
                blobs.append(node.object)
            blobs.extend(node.properties)
            if node.transform is not None:
                blobs.append(node.transform)
        if self.animation is not None:
            blobs.append(self.animation)
        commands = "\n".join(
            f'_cmd("{base64.b64encode(blob).decode("ascii")}");' for blob in blobs
        )
        viewer_root = Path(meshcat.__file__).parent / "viewer" / "dist"
        script = (viewer_root / "main.min.js").read_text(encoding="utf-8")
        # The script names two URLs, in string literals only: the XHTML namespace and
        # the default WebSocket address (unused offline). "\/" is "/" in a JS string,
        # so escaping the slashes keeps their values and leaves no address in the file.
        script = _URL_SCHEME.sub(lambda match: match.group(1) + r":\/\/", script)
        return _HTML.format(script=script, commands=commands)

    def close(self) -> None:
        """Nothing to release."""


_HTML = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>brachio: MeshCat</title>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>
{script}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
function _cmd(b64) {{
  var text = atob(b64), bytes = new Uint8Array(text.length);
  for (var i = 0; i < text.length; i++) bytes[i] = text.charCodeAt(i);
  viewer.handle_command_bytearray(bytes);
}}
{commands}
</script>
</body>
</html>
"""


__all__ = ["SceneRecorder"]
