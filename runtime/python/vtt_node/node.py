"""A vtt node in Python: the node protocol (docs/node-protocol.md) over iceoryx2's Python
bindings (PyPI `iceoryx2`, the version of the Rust crate). Units and frames are those of the
messages (metres, newtons, seconds; world frame, z up)."""

import ctypes
import json
import os
import signal
import sys
import time

from . import messages as m

try:  # `--describe` (vtt check, vtt plugins) needs no transport
    import iceoryx2 as iox
except ImportError as e:
    iox, _NO_IOX = None, e

MAX_GRAPH_NODES = 64
STOP_EVENT = 1
READER_WAIT_S = 10.0
ACK_WAIT_S = 1.0
# Requests a client may have in flight, as the Rust SDK opens the service.
MAX_ACTIVE_REQUESTS = 4
# How long a client polls for an answer before it sleeps on the responses event.
SPIN_S = 300e-6
# (history, buffer) of the graph's topics: streams (tree, sequence, trajectory) and the mesh.
STREAM = (16, 4096)
LATEST = (1, 2)

LOG, READY, DONE, FAILED = 0, 1, 2, 3
DEBUG, INFO, WARN, ERROR = 0, 1, 2, 3


class StopRequested(Exception):
    """The launcher (or a signal) asked the node to stop."""


def _copy(sample, msg_type):
    """A copy of a sample's payload as a `msg_type`, the sample given back."""
    value = msg_type.from_buffer_copy(ctypes.string_at(sample.payload_ptr, ctypes.sizeof(msg_type)))
    sample.delete()
    return value


class Input:
    """A reader of one topic of single messages."""

    def __init__(self, node, port, msg_type, qos):
        service = node.spec["inputs"][port]
        self.port, self.msg_type = port, msg_type
        self._node = node
        self.subscriber = node.topic(service, msg_type, qos).subscriber_builder().create()
        self.listener = node.event(service).listener_builder().create()
        node.announce(service)

    def receive(self):
        """The oldest queued message, or None."""
        sample = self.subscriber.receive()
        if sample is None:
            return None
        self._node.msgs_in += 1
        return _copy(sample, self.msg_type)

    def wait(self, timeout_s):
        """Sleeps until a writer announces data, or `timeout_s` seconds."""
        self.listener.timed_wait(iox.Duration.from_secs_f64(timeout_s))


class Mesh:
    """A terrain mesh: `header` (`TerrainMeshHeader`), `vertices` (a ctypes array of
    `TerrainVertex`, metres, world frame) and `triangles` (of `TerrainTriangle`: vertex indices
    and class), copied out of shared memory."""

    def __init__(self, header, vertices, triangles):
        self.header, self.vertices, self.triangles = header, vertices, triangles


class MeshInput:
    """The two slice inputs of the terrain mesh, `vertices` and `triangles`, each with the
    mesh header as iceoryx2 user header; both keep the last mesh (history 1)."""

    PORTS = (("vertices", m.TerrainVertex), ("triangles", m.TerrainTriangle))

    def __init__(self, node):
        self._node, self._readers = node, []
        for port, item in self.PORTS:
            service = node.spec["inputs"][port]
            topic = node.topic(service, iox.Slice[item], LATEST, m.TerrainMeshHeader)
            self._readers.append((port, item, topic.subscriber_builder().create()))
            node.announce(service)
        self._wake = node.event(node.spec["inputs"]["vertices"]).listener_builder().create()

    def _newest(self, port, item, subscriber):
        newest = None
        while (sample := subscriber.receive()) is not None:
            header = m.TerrainMeshHeader.from_buffer_copy(sample.user_header().contents)
            count = header.vertex_count if port == "vertices" else header.triangle_count
            # iceoryx2 0.10's Python `Slice.len()` is the payload's length in bytes, not in
            # items (iceoryx2 issue #1533); either is accepted, nothing past it is read.
            length = sample.payload().len()
            if length not in (count, count * ctypes.sizeof(item)):
                sample.delete()
                raise ValueError(f"`{port}`: a slice of {length} where the header says {count} items")
            raw = ctypes.string_at(sample.payload_ptr, count * ctypes.sizeof(item))
            newest = (header, (item * count).from_buffer_copy(raw))
            sample.delete()
            self._node.msgs_in += 1
        return newest

    def receive(self, timeout_s):
        deadline = time.monotonic() + timeout_s
        halves = {}
        while True:
            for port, item, subscriber in self._readers:
                if (got := self._newest(port, item, subscriber)) is not None:
                    halves[port] = got
            if len(halves) == 2:
                (hv, verts), (ht, tris) = halves["vertices"], halves["triangles"]
                if hv.mesh_id == ht.mesh_id:
                    return Mesh(hv, verts, tris)
            what = f"no terrain mesh on `vertices` and `triangles` within {timeout_s} s"
            self._node.nap(self._wake, deadline, what)


class Output:
    """A writer of one topic of single messages."""

    def __init__(self, node, port, msg_type, qos):
        service = node.spec["outputs"][port]
        self.port = port
        self._node = node
        self._readers = node.spec["readers"].get(port, 0)
        self._waited = False
        self.topic = node.topic(service, msg_type, qos)
        self.publisher = self.topic.publisher_builder().create()
        self.notifier = node.event(service).notifier_builder().create()
        self.joins = node.event(service + "/joined").listener_builder().create()

    def _await_readers(self):
        deadline = time.monotonic() + READER_WAIT_S
        while self.topic.dynamic_config.number_of_subscribers < self._readers:
            left = deadline - time.monotonic()
            if left <= 0 or self._node.stop_requested():
                break
            self.joins.timed_wait(iox.Duration.from_secs_f64(min(left, 0.1)))
        self.publisher.update_connections()

    def send(self, value):
        """Sends `value` (the first send waits for the graph's readers) and wakes them."""
        if not self._waited:
            self._waited = True
            self._await_readers()
        self.publisher.send_copy(value)
        self._node.msgs_out += 1
        self.notifier.notify()


class StaticsClient:
    """Asks the graph's statics server whether poses stand (port `statics`, one question at a
    time): numbered requests, each answer checked against its question; a question sent while
    no server is connected waits for one (servers announce themselves on `S/responses`)."""

    def __init__(self, node, port="statics", timeout_s=10.0):
        service = node.spec["inputs"][port]
        rr = (
            node._builder(service)
            .request_response(m.StaticsRequest, m.StaticsResponse)
            .max_clients(MAX_GRAPH_NODES)
            .max_servers(4)
            .max_nodes(MAX_GRAPH_NODES)
            .max_active_requests_per_client(MAX_ACTIVE_REQUESTS)
            .max_response_buffer_size(2)
            .open_or_create_with_attributes(node._verifier)
        )
        self._node, self.port, self.timeout_s = node, port, timeout_s
        self.client = rr.client_builder().create()
        self.requests = node.event(service + "/requests").notifier_builder().create()
        self.responses = node.event(service + "/responses").listener_builder().create()
        self.next_id = 1

    def _sleep(self, deadline):
        self._node.nap(self.responses, deadline, f"no answer on `{self.port}` within {self.timeout_s} s")

    def ask(self, request):
        """The server's answer (`StaticsResponse`) to `request` (`StaticsRequest`; its
        `schema_version` and `request_id` are set here)."""
        request.schema_version, request.request_id = m.SCHEMA_VERSION, self.next_id
        self.next_id += 1
        deadline = time.monotonic() + self.timeout_s
        while (pending := self.client.send_copy(request)).number_of_server_connections == 0:
            pending.delete()
            self._sleep(deadline)
        self.requests.notify()
        self._node.msgs_out += 1
        spin_until = time.monotonic() + SPIN_S
        while (response := pending.receive()) is None:
            if time.monotonic() > spin_until:
                self._sleep(deadline)
        answer = _copy(response, m.StaticsResponse)
        pending.delete()
        self._node.msgs_in += 1
        if answer.request_id != request.request_id:
            raise ValueError(f"`{self.port}`: answer {answer.request_id} to request {request.request_id}")
        return answer


class Node:
    """One node of a launch. `Node(descriptor)` answers `--describe` (and exits), reads the
    spec the launcher wrote and joins the launch's iceoryx2 namespace."""

    def __init__(self, descriptor):
        if "--describe" in sys.argv[1:]:
            print(json.dumps(descriptor, indent=2))
            sys.exit(0)
        if iox is None:
            sys.exit(f"{descriptor['name']}: {_NO_IOX} (pip install iceoryx2==0.10.0)")
        path = os.environ.get("VTT_NODE_SPEC")
        if not path:
            sys.exit(f"{descriptor['name']}: VTT_NODE_SPEC is not set (run me with vtt launch)")
        with open(path) as f:
            self.spec = json.load(f)
        self.descriptor = descriptor
        self.msgs_in = self.msgs_out = 0
        self._signalled = False
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, self._on_signal)
        cfg = iox.config.default()
        cfg.global_cfg.prefix = iox.FileName.new(self.spec["iox_prefix"])
        cfg.global_cfg.root_path = iox.Path.new(self.spec["iox_root"])
        self.node = (
            iox.NodeBuilder.new()
            .name(iox.NodeName.new(self.spec["id"]))
            .config(cfg)
            .signal_handling_mode(iox.SignalHandlingMode.Disabled)
            .create(iox.ServiceType.Ipc)
        )
        key, value = iox.AttributeKey.new(m.SCHEMA_ATTRIBUTE), iox.AttributeValue.new(str(m.SCHEMA_VERSION))
        self._verifier = iox.AttributeVerifier.new().require(key, value)
        status = (
            self._builder("vtt/status")
            .publish_subscribe(m.NodeEvent)
            .max_publishers(MAX_GRAPH_NODES)
            .max_subscribers(4)
            .max_nodes(MAX_GRAPH_NODES)
            .subscriber_max_buffer_size(1024)
            .history_size(0)
            .open_or_create_with_attributes(self._verifier)
        )
        self._status = status.publisher_builder().create()
        self._status_event = self.event("vtt/status").notifier_builder().create()
        self._control = self.event("vtt/control").listener_builder().create()
        self._ack = self.event("vtt/ack").listener_builder().create()
        self._stop = False
        self._outputs = []

    def _on_signal(self, *_):
        self._signalled = True

    def _builder(self, name):
        return self.node.service_builder(iox.ServiceName.new(name))

    def event(self, name):
        """The event service `name` of the launch."""
        return (
            self._builder(name)
            .event()
            .max_notifiers(MAX_GRAPH_NODES)
            .max_listeners(MAX_GRAPH_NODES)
            .max_nodes(MAX_GRAPH_NODES)
            .open_or_create_with_attributes(self._verifier)
        )

    def topic(self, name, msg_type, qos, header=None):
        """The publish-subscribe service `name` of `msg_type` (or `iox.Slice[T]`) with `qos`
        (history, buffer) and, for a slice, the user header type `header`."""
        builder = self._builder(name).publish_subscribe(msg_type)
        if header is not None:
            builder = builder.user_header(header)
        return (
            builder
            .history_size(qos[0])
            .subscriber_max_buffer_size(qos[1])
            .max_publishers(4)
            .max_subscribers(16)
            .max_nodes(MAX_GRAPH_NODES)
            .enable_safe_overflow(True)
            .open_or_create_with_attributes(self._verifier)
        )

    def announce(self, service):
        """Tells the writers of topic `service` that a reader subscribed (`S/joined`), so that
        they update their connections and hand it their history."""
        self.event(service + "/joined").notifier_builder().create().notify()

    @property
    def params(self):
        """Every declared param, defaults filled in."""
        return self.spec["params"]

    def section(self, name):
        """A shared section of the graph (`robot`, `constraints`, `terrain`, `plan`)."""
        return self.spec["graph"][name]

    def input(self, port, msg_type, qos=STREAM):
        return Input(self, port, msg_type, qos)

    def receive_mesh(self, timeout_s=30.0):
        """The terrain mesh of the `vertices` and `triangles` inputs (docs/node-protocol.md,
        section 4), waiting up to `timeout_s` seconds for both halves of one mesh."""
        return MeshInput(self).receive(timeout_s)

    def output(self, port, msg_type, qos=STREAM):
        out = Output(self, port, msg_type, qos)
        self._outputs.append(out)
        return out

    def nap(self, listener, deadline, what):
        """Sleeps on the event `listener` until it fires, 0.05 s pass or `deadline` (a
        `time.monotonic()`); raises `TimeoutError(what)` past the deadline and `StopRequested`
        once the node is asked to stop."""
        left = deadline - time.monotonic()
        if left <= 0:
            raise TimeoutError(what)
        if self.stop_requested():
            raise StopRequested()
        listener.timed_wait(iox.Duration.from_secs_f64(min(left, 0.05)))

    def stop_requested(self):
        """True once the launcher asked the node to stop (event 1 on `vtt/control`) or a
        SIGINT or SIGTERM arrived."""
        for activation in self._control.try_wait():
            self._stop |= activation.id.as_value == STOP_EVENT
        return self._stop or self._signalled

    def _send(self, kind, level, text):
        e = m.NodeEvent(schema_version=m.SCHEMA_VERSION, kind=kind, level=level)
        node_id = self.spec["id"].encode()[: m.EVENT_NODE_ID_CAPACITY]
        e.node_id_len = len(node_id)
        ctypes.memmove(e.node_id, node_id, len(node_id))
        raw = text.encode()[: m.EVENT_TEXT_CAPACITY]
        e.text_len = len(raw)
        ctypes.memmove(e.text, raw, len(raw))
        e.msgs_in, e.msgs_out = self.msgs_in, self.msgs_out
        self._status.send_copy(e)
        self._status_event.notify()

    def log(self, text, level=INFO):
        """A log line to the launcher (it echoes `INFO` and above)."""
        self._send(LOG, level, text)

    def _final(self, kind, text):
        """The final status event, held until the launcher says it read it (at most 1 s)."""
        self._send(kind, ERROR if kind == FAILED else INFO, text)
        deadline = time.monotonic() + ACK_WAIT_S
        while (left := deadline - time.monotonic()) > 0:
            acks = self._ack.timed_wait(iox.Duration.from_secs_f64(left))
            if any(a.id.as_value == self.spec["index"] for a in acks):
                return

    def run(self, body):
        """Runs `body(node)` and reports how it ended: done (exit 0), a stop request (exit 0)
        or a failure with its reason (exit 1). A node that opened outputs stays up after done,
        its messages readable, until it is stopped."""
        try:
            body(self)
        except StopRequested:
            pass
        except Exception as e:  # the reason goes to the launcher, then the exit code says it
            self._final(FAILED, f"{type(e).__name__}: {e}")
            sys.exit(1)
        self._final(DONE, "")
        while self._outputs and not self.stop_requested():
            time.sleep(0.01)
        sys.exit(0)
