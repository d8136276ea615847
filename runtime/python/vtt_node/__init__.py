"""The vtt node SDK for Python: a node of a vtt graph over iceoryx2 shared memory, speaking
the node protocol of docs/node-protocol.md. Message classes are generated from the Rust
types (`vtt schemas --python`)."""

from . import messages
from .node import LATEST, STREAM, Input, Mesh, Node, Output, StaticsClient, StopRequested

__all__ = ["messages", "Node", "Input", "Mesh", "Output", "StaticsClient", "StopRequested", "STREAM", "LATEST"]
