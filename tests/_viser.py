"""What a raw websocket client of the explorer sends so that viser counts it (the tests'
stand-in for a page): viser registers a client from its first camera message."""

from __future__ import annotations

CAMERA_MESSAGE = {
    "type": "ViewerCameraMessage",
    "wxyz": (1.0, 0.0, 0.0, 0.0),
    "position": (0.0, 0.0, 5.0),
    "fov": 0.5,
    "near": 0.01,
    "far": 100.0,
    "image_height": 600,
    "image_width": 800,
    "look_at": (0.0, 0.0, 0.0),
    "up_direction": (0.0, 1.0, 0.0),
}
"""A camera message as viser's client sends it (msgpack-encode it before sending)."""
