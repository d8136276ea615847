//! Typed ports: a publish-subscribe service paired with an event service of the same name, so
//! readers sleep in a WaitSet until a writer announces data.

use std::cell::Cell;
use std::fmt::Debug;
use std::rc::Rc;

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use crate::transport::{self, Svc, MAX_GRAPH_NODES};
use crate::SdkError;

/// Buffering of one topic. Writer and readers of a topic must use the same value; each
/// message type's helpers fix it in one place.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Qos {
    /// Messages kept for late readers.
    pub history: usize,
    /// Messages a reader may have queued before the oldest is overwritten.
    pub buffer: usize,
}

impl Qos {
    /// Only the newest message matters (terrain mesh, final results).
    pub const LATEST: Qos = Qos {
        history: 1,
        buffer: 2,
    };
    /// A stream in which every message matters (tree growth, trajectory frames).
    pub const STREAM: Qos = Qos {
        history: 16,
        buffer: 4096,
    };
}

/// Message counters shared by all ports of a node (reported to the launcher).
#[derive(Debug, Default)]
pub(crate) struct Counters {
    pub msgs_in: Cell<u64>,
    pub msgs_out: Cell<u64>,
}

/// Something a node can sleep on until data arrives.
pub trait Wakeable {
    /// The port name, for messages.
    fn port(&self) -> &str;
    /// The event listener that fires when data arrives.
    fn listener(&self) -> &Listener<Svc>;
}

macro_rules! open_topic {
    ($node:expr, $name:expr, $ty:ty, $qos:expr) => {
        $node
            .service_builder(&transport::service_name($name)?)
            .publish_subscribe::<$ty>()
            .history_size($qos.history)
            .subscriber_max_buffer_size($qos.buffer)
            .max_publishers(4)
            .max_subscribers(16)
            .max_nodes(MAX_GRAPH_NODES)
            .enable_safe_overflow(true)
    };
}

fn open_err(name: &str, e: impl Debug) -> SdkError {
    SdkError::transport(&format!("open topic {name:?}"), e)
}

/// Writer of single messages of type `T`.
pub struct Output<T: Debug + ZeroCopySend + Copy + 'static> {
    port: String,
    publisher: Publisher<Svc, T, ()>,
    notifier: Notifier<Svc>,
    counters: Rc<Counters>,
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Output<T> {
    pub(crate) fn open(
        node: &Node<Svc>,
        port: &str,
        service: &str,
        qos: Qos,
        counters: Rc<Counters>,
    ) -> Result<Self, SdkError> {
        let topic = open_topic!(node, service, T, qos)
            .open_or_create_with_attributes(&transport::schema_verifier()?)
            .map_err(|e| open_err(service, e))?;
        let publisher = topic
            .publisher_builder()
            .create()
            .map_err(|e| SdkError::transport("create publisher", e))?;
        let notifier = transport::open_event(node, service)?
            .notifier_builder()
            .create()
            .map_err(|e| SdkError::transport("create notifier", e))?;
        Ok(Self {
            port: port.into(),
            publisher,
            notifier,
            counters,
        })
    }

    /// Sends one message and wakes the readers.
    pub fn send(&self, value: &T) -> Result<(), SdkError> {
        self.publisher
            .send_copy(*value)
            .map_err(|e| SdkError::transport(&format!("send on {}", self.port), e))?;
        self.counters.msgs_out.set(self.counters.msgs_out.get() + 1);
        self.notifier
            .notify()
            .map_err(|e| SdkError::transport(&format!("notify on {}", self.port), e))?;
        Ok(())
    }
}

/// Reader of single messages of type `T`.
pub struct Input<T: Debug + ZeroCopySend + Copy + 'static> {
    port: String,
    subscriber: Subscriber<Svc, T, ()>,
    listener: Listener<Svc>,
    counters: Rc<Counters>,
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Input<T> {
    pub(crate) fn open(
        node: &Node<Svc>,
        port: &str,
        service: &str,
        qos: Qos,
        counters: Rc<Counters>,
    ) -> Result<Self, SdkError> {
        let topic = open_topic!(node, service, T, qos)
            .open_or_create_with_attributes(&transport::schema_verifier()?)
            .map_err(|e| open_err(service, e))?;
        let subscriber = topic
            .subscriber_builder()
            .create()
            .map_err(|e| SdkError::transport("create subscriber", e))?;
        let listener = transport::open_event(node, service)?
            .listener_builder()
            .create()
            .map_err(|e| SdkError::transport("create listener", e))?;
        Ok(Self {
            port: port.into(),
            subscriber,
            listener,
            counters,
        })
    }

    /// Takes the oldest queued message, if any.
    pub fn try_recv(&self) -> Result<Option<T>, SdkError> {
        let sample = self
            .subscriber
            .receive()
            .map_err(|e| SdkError::transport(&format!("receive on {}", self.port), e))?;
        Ok(sample.map(|s| {
            self.counters.msgs_in.set(self.counters.msgs_in.get() + 1);
            *s.payload()
        }))
    }
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Wakeable for Input<T> {
    fn port(&self) -> &str {
        &self.port
    }
    fn listener(&self) -> &Listener<Svc> {
        &self.listener
    }
}

/// Writer of slices of `T` with a user header `H` (e.g. the terrain mesh).
pub struct SliceOutput<
    T: Debug + ZeroCopySend + Copy + 'static,
    H: Debug + ZeroCopySend + Copy + 'static,
> {
    port: String,
    publisher: Publisher<Svc, [T], H>,
    notifier: Notifier<Svc>,
    counters: Rc<Counters>,
}

impl<
        T: Debug + ZeroCopySend + Copy + 'static,
        H: Debug + ZeroCopySend + Copy + Default + 'static,
    > SliceOutput<T, H>
{
    pub(crate) fn open(
        node: &Node<Svc>,
        port: &str,
        service: &str,
        qos: Qos,
        counters: Rc<Counters>,
    ) -> Result<Self, SdkError> {
        let topic = open_topic!(node, service, [T], qos)
            .user_header::<H>()
            .open_or_create_with_attributes(&transport::schema_verifier()?)
            .map_err(|e| open_err(service, e))?;
        let publisher = topic
            .publisher_builder()
            .initial_max_slice_len(1)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| SdkError::transport("create slice publisher", e))?;
        let notifier = transport::open_event(node, service)?
            .notifier_builder()
            .create()
            .map_err(|e| SdkError::transport("create notifier", e))?;
        Ok(Self {
            port: port.into(),
            publisher,
            notifier,
            counters,
        })
    }

    /// Sends `header` with a copy of `items` and wakes the readers.
    pub fn send(&self, header: &H, items: &[T]) -> Result<(), SdkError> {
        let mut sample = self
            .publisher
            .loan_slice_uninit(items.len())
            .map_err(|e| SdkError::transport(&format!("loan on {}", self.port), e))?;
        *sample.user_header_mut() = *header;
        let sample = sample.write_from_slice(items);
        sample
            .send()
            .map_err(|e| SdkError::transport(&format!("send on {}", self.port), e))?;
        self.counters.msgs_out.set(self.counters.msgs_out.get() + 1);
        self.notifier
            .notify()
            .map_err(|e| SdkError::transport(&format!("notify on {}", self.port), e))?;
        Ok(())
    }
}

/// Reader of slices of `T` with a user header `H`.
pub struct SliceInput<
    T: Debug + ZeroCopySend + Copy + 'static,
    H: Debug + ZeroCopySend + Copy + 'static,
> {
    port: String,
    subscriber: Subscriber<Svc, [T], H>,
    listener: Listener<Svc>,
    counters: Rc<Counters>,
}

impl<
        T: Debug + ZeroCopySend + Copy + 'static,
        H: Debug + ZeroCopySend + Copy + Default + 'static,
    > SliceInput<T, H>
{
    pub(crate) fn open(
        node: &Node<Svc>,
        port: &str,
        service: &str,
        qos: Qos,
        counters: Rc<Counters>,
    ) -> Result<Self, SdkError> {
        let topic = open_topic!(node, service, [T], qos)
            .user_header::<H>()
            .open_or_create_with_attributes(&transport::schema_verifier()?)
            .map_err(|e| open_err(service, e))?;
        let subscriber = topic
            .subscriber_builder()
            .create()
            .map_err(|e| SdkError::transport("create subscriber", e))?;
        let listener = transport::open_event(node, service)?
            .listener_builder()
            .create()
            .map_err(|e| SdkError::transport("create listener", e))?;
        Ok(Self {
            port: port.into(),
            subscriber,
            listener,
            counters,
        })
    }

    /// Takes the oldest queued message (header and a copy of the slice), if any.
    pub fn try_recv(&self) -> Result<Option<(H, Vec<T>)>, SdkError> {
        let sample = self
            .subscriber
            .receive()
            .map_err(|e| SdkError::transport(&format!("receive on {}", self.port), e))?;
        Ok(sample.map(|s| {
            self.counters.msgs_in.set(self.counters.msgs_in.get() + 1);
            (*s.user_header(), s.payload().to_vec())
        }))
    }
}

impl<T: Debug + ZeroCopySend + Copy + 'static, H: Debug + ZeroCopySend + Copy + 'static> Wakeable
    for SliceInput<T, H>
{
    fn port(&self) -> &str {
        &self.port
    }
    fn listener(&self) -> &Listener<Svc> {
        &self.listener
    }
}
