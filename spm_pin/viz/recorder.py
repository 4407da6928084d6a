"""A meshcat scene recorder: meshcat's commands captured into a self-contained HTML page."""

from __future__ import annotations

import base64
import html
from pathlib import Path
from typing import Any

import meshcat.servers.zmqserver as _mc_server
import umsgpack
from meshcat.servers.tree import SceneTree, find_node, walk

__all__ = ["SceneRecorder"]


def _create_command(data: bytes) -> str:
    """One drawing command of meshcat's static HTML (as its zmq server writes it)."""
    return (
        '\nfetch("data:application/octet-binary;base64,{}")\n'
        "    .then(res => res.arrayBuffer())\n"
        "    .then(buffer => viewer.handle_command_bytearray(new Uint8Array(buffer)));\n    "
    ).format(base64.b64encode(data).decode("utf-8"))


_STATIC_HTML = """
<!DOCTYPE html>
<html>
    <head> <meta charset=utf-8> <title>{title}</title> </head>
    <body>
        <div id="meshcat-pane">
        </div>
        <script>
            {mainminjs}
        </script>
        <script>
            var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
            {commands}
        </script>
         <style>
            body {{margin: 0; }}
            #meshcat-pane {{
                width: 100vw;
                height: 100vh;
                overflow: hidden;
            }}
        </style>
        <script id="embedded-json"></script>
    </body>
</html>
"""


class SceneRecorder:
    """An in-process stand-in for meshcat's zmq server window (``meshcat.visualizer.ViewerWindow``).

    Use as ``meshcat.Visualizer(window=SceneRecorder())``. Every command is lowered and packed exactly as
    ``ViewerWindow.send`` does and stored in a scene tree exactly as meshcat's server stores it;
    :meth:`get_scene` (and so ``Visualizer.static_html()``) returns the server's static HTML. The
    lowered commands are kept in :attr:`commands` for inspection (tests).
    """

    server_proc = None
    web_url = ""
    zmq_url = ""

    def __init__(self) -> None:
        self.tree = SceneTree()
        self.commands: list[dict[str, Any]] = []

    def send(self, command: Any) -> None:
        """Record one meshcat command (``SetObject``, ``SetTransform``, ``SetProperty``, ...)."""
        cmd = command.lower()
        self.commands.append(cmd)
        data = umsgpack.packb(cmd)
        kind = cmd["type"]
        path = [p for p in cmd["path"].split("/") if p]
        if kind == "set_transform":
            find_node(self.tree, path).transform = data
        elif kind == "set_object":
            node = find_node(self.tree, path)
            node.object = data
            node.properties = []
        elif kind == "set_property":
            find_node(self.tree, path).properties.append(data)
        elif kind == "set_animation":
            find_node(self.tree, path).animation = data
        elif kind == "delete":
            if path:
                parent = find_node(self.tree, path[:-1])
                parent.pop(path[-1], None)
            else:
                self.tree = SceneTree()

    def get_scene(self, title: str = "MeshCat") -> str:
        """The static, self-contained HTML of the scene (meshcat's JavaScript inlined)."""
        commands = []
        for node in walk(self.tree):
            if node.object is not None:
                commands.append(_create_command(node.object))
            for p in node.properties:
                commands.append(_create_command(p))
            if node.transform is not None:
                commands.append(_create_command(node.transform))
            if node.animation is not None:
                commands.append(_create_command(node.animation))
        js = (Path(_mc_server.VIEWER_ROOT) / "main.min.js").read_text(encoding="utf-8")
        return _STATIC_HTML.format(title=html.escape(title), mainminjs=js, commands="".join(commands))

    def connect_zmq(self) -> None:  # ViewerWindow API, nothing to connect
        """No-op (ViewerWindow API)."""

    def close(self) -> None:
        """No-op (ViewerWindow API)."""
