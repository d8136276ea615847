//! The launch's private iceoryx2 namespace and the services every graph has.
//!
//! Each launch gets its own file prefix (`vtt<pid>_<nonce>_`, shared memory in /dev/shm) and its
//! own root directory (`/dev/shm/vtt-iox2/<pid>_<nonce>`), so two launches on one machine never
//! see each other's services, and the launcher can remove everything of a launch, including what
//! a SIGKILLed node left, by prefix.

use iceoryx2::prelude::*;
use iceoryx2::service::attribute::{AttributeKey, AttributeValue, AttributeVerifier};
use iceoryx2::service::builder::event::{EventCreateError, EventOpenError, EventOpenOrCreateError};
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeCreateError, PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError,
};
use iceoryx2::service::builder::request_response::{
    RequestResponseCreateError, RequestResponseOpenError, RequestResponseOpenOrCreateError,
};
use vtt_schemas::{SCHEMA_ATTRIBUTE, SCHEMA_VERSION};

use crate::SdkError;

/// The iceoryx2 service flavour used everywhere: inter-process, shared memory.
pub type Svc = ipc::Service;

/// Service on which every node publishes its [`vtt_schemas::NodeEvent`]s to the launcher.
pub const STATUS_SERVICE: &str = "vtt/status";
/// Event service on which the launcher asks every node to stop.
pub const CONTROL_SERVICE: &str = "vtt/control";
/// Event id of a stop request on [`CONTROL_SERVICE`].
pub const STOP_EVENT: usize = 1;
/// Event service on which the launcher confirms that it has read a node's final status event
/// (event id = the node's [`crate::NodeSpec::index`]).
pub const ACK_SERVICE: &str = "vtt/ack";
/// Parent of every launch's iceoryx2 root directory (node and service files, event sockets).
/// It is on tmpfs: iceoryx2 fsyncs each file it writes there, which on a disk file system
/// costs about a millisecond each and made start-up of a graph 40 ms slower.
pub const ROOT_PARENT: &str = "/dev/shm/vtt-iox2";
/// Upper bound of nodes (processes, the launcher included) in one launch.
pub const MAX_GRAPH_NODES: usize = 64;

/// The iceoryx2 configuration of one launch.
pub fn config(prefix: &str, root: &str) -> Result<Config, SdkError> {
    let mut cfg = Config::default();
    cfg.global.prefix = FileName::new(prefix.as_bytes())
        .map_err(|e| SdkError::transport(&format!("bad iceoryx2 prefix {prefix:?}"), e))?;
    let root_path = Path::new(root.as_bytes())
        .map_err(|e| SdkError::transport(&format!("bad iceoryx2 root {root:?}"), e))?;
    cfg.global.set_root_path(&root_path);
    Ok(cfg)
}

/// Creates an iceoryx2 node of the launch named `name`.
pub fn create_node(prefix: &str, root: &str, name: &str) -> Result<Node<Svc>, SdkError> {
    build_node(config(prefix, root)?, name)
}

/// Creates the launcher's own iceoryx2 node. It never runs iceoryx2's dead-node cleanup (on
/// creation, on opening a service, on drop): a node SIGKILLed while it was creating a service
/// leaves a half-initialised segment that the cleanup waits for without end (found by the
/// kill soak, `tests/tests/soak.rs`). The launcher removes every file of its launch by prefix
/// instead (`vtt::cleanup`), so it cannot hang on a child's death.
pub fn create_supervisor_node(prefix: &str, root: &str, name: &str) -> Result<Node<Svc>, SdkError> {
    let mut cfg = config(prefix, root)?;
    cfg.global.node.cleanup_dead_nodes_on_creation = false;
    cfg.global.node.cleanup_dead_nodes_on_destruction = false;
    cfg.global.service.cleanup_dead_nodes_on_open = false;
    build_node(cfg, name)
}

fn build_node(cfg: Config, name: &str) -> Result<Node<Svc>, SdkError> {
    let node_name =
        NodeName::new(name).map_err(|e| SdkError::transport(&format!("node name {name:?}"), e))?;
    NodeBuilder::new()
        .name(&node_name)
        .config(&cfg)
        .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
        .create::<Svc>()
        .map_err(|e| SdkError::transport("create iceoryx2 node", e))
}

/// The schema-version attribute every vtt service is created with and opened against.
pub fn schema_verifier() -> Result<AttributeVerifier, SdkError> {
    let key = AttributeKey::new(SCHEMA_ATTRIBUTE.as_bytes())
        .map_err(|e| SdkError::transport("schema attribute key", e))?;
    let value = AttributeValue::new(SCHEMA_VERSION.to_string().as_bytes())
        .map_err(|e| SdkError::transport("schema attribute value", e))?;
    AttributeVerifier::new()
        .require(&key, &value)
        .map_err(|e| SdkError::transport("schema attribute", e))
}

/// Parses a service name.
pub fn service_name(name: &str) -> Result<ServiceName, SdkError> {
    ServiceName::new(name).map_err(|e| SdkError::transport(&format!("service name {name:?}"), e))
}

/// Opens (or creates) the event service that wakes readers of `name`.
pub fn open_event(
    node: &Node<Svc>,
    name: &str,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<Svc>, SdkError> {
    let (service, verifier) = (service_name(name)?, schema_verifier()?);
    reopen(|| {
        node.service_builder(&service)
            .event()
            .max_notifiers(MAX_GRAPH_NODES)
            .max_listeners(MAX_GRAPH_NODES)
            .max_nodes(MAX_GRAPH_NODES)
            .open_or_create_with_attributes(&verifier)
    })
    .map_err(|e| SdkError::transport(&format!("open event service {name:?}"), e))
}

/// How many times [`reopen`] tries again.
const REOPEN_TRIES: usize = 3;

/// An error of opening a service that a signal caused: iceoryx2 waits while another process
/// creates the same service, and a stop's SIGINT ends that wait.
pub trait Interruptible {
    /// True when a signal interrupted the open.
    fn interrupted(&self) -> bool;
}

impl Interruptible for EventOpenOrCreateError {
    fn interrupted(&self) -> bool {
        matches!(
            self,
            Self::EventOpenError(EventOpenError::Interrupt)
                | Self::EventCreateError(EventCreateError::Interrupt)
        )
    }
}

impl Interruptible for PublishSubscribeOpenOrCreateError {
    fn interrupted(&self) -> bool {
        matches!(
            self,
            Self::PublishSubscribeOpenError(PublishSubscribeOpenError::Interrupt)
                | Self::PublishSubscribeCreateError(PublishSubscribeCreateError::Interrupt)
        )
    }
}

impl Interruptible for RequestResponseOpenOrCreateError {
    fn interrupted(&self) -> bool {
        matches!(
            self,
            Self::RequestResponseOpenError(RequestResponseOpenError::Interrupt)
                | Self::RequestResponseCreateError(RequestResponseCreateError::Interrupt)
        )
    }
}

/// `open` (of a service), tried again while a signal interrupted it, up to [`REOPEN_TRIES`]
/// times. A node stopped while it opens its ports finishes opening them, so that it reads
/// what already came and ends as stopped, not with a transport error that is not the cause.
pub fn reopen<T, E: Interruptible>(mut open: impl FnMut() -> Result<T, E>) -> Result<T, E> {
    let mut tries = 0;
    loop {
        match open() {
            Err(e) if e.interrupted() && tries < REOPEN_TRIES => tries += 1,
            done => return done,
        }
    }
}

/// Opens (or creates) the launch-wide status service.
pub fn open_status(
    node: &Node<Svc>,
) -> Result<
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<
        Svc,
        vtt_schemas::NodeEvent,
        (),
    >,
    SdkError,
> {
    let (service, verifier) = (service_name(STATUS_SERVICE)?, schema_verifier()?);
    reopen(|| {
        node.service_builder(&service)
            .publish_subscribe::<vtt_schemas::NodeEvent>()
            .max_publishers(MAX_GRAPH_NODES)
            .max_subscribers(4)
            .max_nodes(MAX_GRAPH_NODES)
            .subscriber_max_buffer_size(1024)
            .history_size(0)
            .open_or_create_with_attributes(&verifier)
    })
    .map_err(|e| SdkError::transport("open status service", e))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An open's error: a signal's (true) or another.
    #[derive(Debug, PartialEq)]
    struct Failure(bool);

    impl Interruptible for Failure {
        fn interrupted(&self) -> bool {
            self.0
        }
    }

    /// An open that a signal interrupts `interrupted` times, then gives `then`, through
    /// [`reopen`]: its result and how many times it was called.
    fn opens(interrupted: usize, then: Result<u32, Failure>) -> (Result<u32, Failure>, usize) {
        let mut calls = 0;
        let mut then = Some(then);
        let r = reopen(|| {
            calls += 1;
            match calls <= interrupted {
                true => Err(Failure(true)),
                false => then.take().unwrap(),
            }
        });
        (r, calls)
    }

    #[test]
    fn an_interrupted_open_is_tried_again_a_bounded_number_of_times() {
        assert_eq!(opens(2, Ok(7)), (Ok(7), 3));
        assert_eq!(opens(0, Err(Failure(false))), (Err(Failure(false)), 1));
        assert_eq!(opens(9, Ok(7)), (Err(Failure(true)), REOPEN_TRIES + 1));
    }
}
