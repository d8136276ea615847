//! Typed ports: a publish-subscribe service paired with an event service of the same name, so
//! readers sleep in a WaitSet until a writer announces data.

use std::any::Any;
use std::cell::Cell;
use std::fmt::Debug;
use std::rc::Rc;

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use iceoryx2::sample_mut::SampleMut;
use iceoryx2::sample_mut_uninit::SampleMutUninit;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as TopicFactory;
use std::time::{Duration, Instant};

use crate::transport::{self, Svc, MAX_GRAPH_NODES};
use crate::SdkError;

/// A loaned, not yet written slice sample.
type UninitSlice<T, H> = SampleMutUninit<Svc, [std::mem::MaybeUninit<T>], H>;

/// Items a slice publisher's first data segment holds (a 65 536-vertex mesh is 1.5 MiB).
const INITIAL_SLICE_LEN: usize = 1 << 16;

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
    /// Payload bytes the SDK copied between the node's memory and shared memory (the copying
    /// `send` and `try_recv` of slices; the loaned and borrowed ones copy nothing).
    pub bytes_copied: Cell<u64>,
}

impl Counters {
    pub fn add_copied(&self, bytes: usize) {
        self.bytes_copied
            .set(self.bytes_copied.get() + bytes as u64);
    }
}

/// Something a node can sleep on until data arrives.
pub trait Wakeable {
    /// The port name, for messages.
    fn port(&self) -> &str;
    /// The event listener that fires when data arrives.
    fn listener(&self) -> &Listener<Svc>;
}

/// Opens (or creates) topic `service` of `ty` with `qos` (and a user header type), tried
/// again when a signal interrupted it ([`transport::reopen`]).
macro_rules! open_topic {
    ($node:expr, $service:expr, $ty:ty, $qos:expr $(, header $h:ty)?) => {{
        let name = transport::service_name($service)?;
        let verifier = transport::schema_verifier()?;
        transport::reopen(|| {
            $node
                .service_builder(&name)
                .publish_subscribe::<$ty>()
                .history_size($qos.history)
                .subscriber_max_buffer_size($qos.buffer)
                .max_publishers(4)
                .max_subscribers(16)
                .max_nodes(MAX_GRAPH_NODES)
                .enable_safe_overflow(true)
                $(.user_header::<$h>())?
                .open_or_create_with_attributes(&verifier)
        })
        .map_err(|e| open_err($service, e))?
    }};
}

fn open_err(name: &str, e: impl Debug) -> SdkError {
    SdkError::transport(&format!("open topic {name:?}"), e)
}

/// How long a writer waits, before its first message, for the readers the graph connects to
/// it. Later readers (a restarted node) get the history when they announce themselves.
pub const READER_WAIT: Duration = Duration::from_secs(10);

/// Name of the event service on which readers of `service` announce that they joined.
fn joined(service: &str) -> String {
    format!("{service}/joined")
}

/// Tells the writer of `service` that a reader joined (so it delivers its history).
pub(crate) fn announce(node: &Node<Svc>, service: &str) -> Result<(), SdkError> {
    let n = transport::open_event(node, &joined(service))?
        .notifier_builder()
        .create()
        .map_err(|e| SdkError::transport("create join notifier", e))?;
    let _ = n.notify();
    Ok(())
}

/// The writer side shared by [`Output`] and [`SliceOutput`]: its readers, their join events,
/// and the data event that wakes them.
struct WriterLink {
    port: String,
    expected_readers: usize,
    waited: Cell<bool>,
    joins: Listener<Svc>,
    notifier: Notifier<Svc>,
}

impl WriterLink {
    fn open(
        node: &Node<Svc>,
        port: &str,
        service: &str,
        expected_readers: usize,
    ) -> Result<Self, SdkError> {
        Ok(Self {
            port: port.into(),
            expected_readers,
            waited: Cell::new(false),
            joins: transport::open_event(node, &joined(service))?
                .listener_builder()
                .create()
                .map_err(|e| SdkError::transport("create join listener", e))?,
            notifier: transport::open_event(node, service)?
                .notifier_builder()
                .create()
                .map_err(|e| SdkError::transport("create notifier", e))?,
        })
    }

    /// Before the first message: waits (bounded by [`READER_WAIT`]) until the readers the
    /// graph connects to this port are there, so none misses it. A termination signal ends
    /// the wait (a reader that was killed never comes; the node is being stopped).
    fn await_readers(&self, count: &dyn Fn() -> usize, update: &dyn Fn()) {
        if self.waited.replace(true) {
            return;
        }
        let deadline = Instant::now() + READER_WAIT;
        while count() < self.expected_readers {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() || crate::context::termination_signalled() {
                break;
            }
            let _ = self
                .joins
                .timed_wait(|_| {}, left.min(Duration::from_millis(100)));
        }
        update();
    }

    fn notify(&self) -> Result<(), SdkError> {
        self.notifier
            .notify()
            .map(|_| ())
            .map_err(|e| SdkError::transport(&format!("notify on {}", self.port), e))
    }
}

/// Writer of single messages of type `T`.
pub struct Output<T: Debug + ZeroCopySend + Copy + 'static> {
    topic: Rc<TopicFactory<Svc, T, ()>>,
    publisher: Rc<Publisher<Svc, T, ()>>,
    link: WriterLink,
    counters: Rc<Counters>,
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Output<T> {
    pub(crate) fn open(
        node: &Node<Svc>,
        port: &str,
        service: &str,
        qos: Qos,
        expected_readers: usize,
        counters: Rc<Counters>,
    ) -> Result<Self, SdkError> {
        let topic = open_topic!(node, service, T, qos);
        let publisher = topic
            .publisher_builder()
            .create()
            .map_err(|e| SdkError::transport("create publisher", e))?;
        Ok(Self {
            topic: Rc::new(topic),
            publisher: Rc::new(publisher),
            link: WriterLink::open(node, port, service, expected_readers)?,
            counters,
        })
    }

    /// What keeps the port's samples readable after this handle is dropped.
    pub(crate) fn keep_alive(&self) -> Box<dyn Any> {
        Box::new((self.topic.clone(), self.publisher.clone()))
    }

    /// Sends one message and wakes the readers (the first send waits for them to connect).
    pub fn send(&self, value: &T) -> Result<(), SdkError> {
        self.link.await_readers(
            &|| self.topic.dynamic_config().number_of_subscribers(),
            &|| self.refresh(),
        );
        self.publisher
            .send_copy(*value)
            .map_err(|e| SdkError::transport(&format!("send on {}", self.link.port), e))?;
        self.counters.msgs_out.set(self.counters.msgs_out.get() + 1);
        self.link.notify()
    }

    /// Connects readers that joined since the last send and hands them the history.
    pub fn refresh(&self) {
        let _ = self.publisher.update_connections();
        let _ = self.link.notify();
    }
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Wakeable for Output<T> {
    fn port(&self) -> &str {
        &self.link.port
    }
    /// Fires when a reader joins.
    fn listener(&self) -> &Listener<Svc> {
        &self.link.joins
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
        let topic = open_topic!(node, service, T, qos);
        let subscriber = topic
            .subscriber_builder()
            .create()
            .map_err(|e| SdkError::transport("create subscriber", e))?;
        let listener = transport::open_event(node, service)?
            .listener_builder()
            .create()
            .map_err(|e| SdkError::transport("create listener", e))?;
        announce(node, service)?;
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
    topic: Rc<TopicFactory<Svc, [T], H>>,
    publisher: Rc<Publisher<Svc, [T], H>>,
    link: WriterLink,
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
        expected_readers: usize,
        counters: Rc<Counters>,
    ) -> Result<Self, SdkError> {
        let topic = open_topic!(node, service, [T], qos, header H);
        let publisher = topic
            .publisher_builder()
            // Room for a 65 536-item slice from the start: a first send that outgrows the
            // segment reallocates it, and a reader still mapping the old one loses the chunk
            // (iceoryx2's "Lost chunk"; seen as a viewer that never got the terrain).
            // Larger slices still grow the segment, by powers of two.
            .initial_max_slice_len(INITIAL_SLICE_LEN)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| SdkError::transport("create slice publisher", e))?;
        Ok(Self {
            topic: Rc::new(topic),
            publisher: Rc::new(publisher),
            link: WriterLink::open(node, port, service, expected_readers)?,
            counters,
        })
    }

    /// What keeps the port's samples readable after this handle is dropped.
    pub(crate) fn keep_alive(&self) -> Box<dyn Any> {
        Box::new((self.topic.clone(), self.publisher.clone()))
    }

    /// Sends `header` with a copy of `items` and wakes the readers (the first send waits for
    /// them to connect). [`Self::send_from_fn`] writes in place instead.
    pub fn send(&self, header: &H, items: &[T]) -> Result<(), SdkError> {
        self.counters.add_copied(std::mem::size_of_val(items));
        self.send_with(header, items.len(), |s| s.write_from_slice(items))
    }

    /// Sends `header` with `len` items written straight into the shared-memory sample
    /// (item `i` is `item(i)`): the payload is never staged in a buffer of the node's own.
    pub fn send_from_fn(
        &self,
        header: &H,
        len: usize,
        item: impl FnMut(usize) -> T,
    ) -> Result<(), SdkError> {
        self.send_with(header, len, |s| s.write_from_fn(item))
    }

    /// Loans a `len`-item sample with `header`, lets `write` fill it, sends it and wakes the
    /// readers (the first send waits for them to connect).
    fn send_with(
        &self,
        header: &H,
        len: usize,
        write: impl FnOnce(UninitSlice<T, H>) -> SampleMut<Svc, [T], H>,
    ) -> Result<(), SdkError> {
        self.link.await_readers(
            &|| self.topic.dynamic_config().number_of_subscribers(),
            &|| self.refresh(),
        );
        let port = &self.link.port;
        let mut sample = self
            .publisher
            .loan_slice_uninit(len)
            .map_err(|e| SdkError::transport(&format!("loan on {port}"), e))?;
        *sample.user_header_mut() = *header;
        write(sample)
            .send()
            .map_err(|e| SdkError::transport(&format!("send on {port}"), e))?;
        self.counters.msgs_out.set(self.counters.msgs_out.get() + 1);
        self.link.notify()
    }

    /// Connects readers that joined since the last send and hands them the history.
    pub fn refresh(&self) {
        let _ = self.publisher.update_connections();
        let _ = self.link.notify();
    }
}

impl<T: Debug + ZeroCopySend + Copy + 'static, H: Debug + ZeroCopySend + Copy + 'static> Wakeable
    for SliceOutput<T, H>
{
    fn port(&self) -> &str {
        &self.link.port
    }
    /// Fires when a reader joins.
    fn listener(&self) -> &Listener<Svc> {
        &self.link.joins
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
        let topic = open_topic!(node, service, [T], qos, header H);
        let subscriber = topic
            .subscriber_builder()
            .create()
            .map_err(|e| SdkError::transport("create subscriber", e))?;
        let listener = transport::open_event(node, service)?
            .listener_builder()
            .create()
            .map_err(|e| SdkError::transport("create listener", e))?;
        announce(node, service)?;
        Ok(Self {
            port: port.into(),
            subscriber,
            listener,
            counters,
        })
    }

    /// Takes the oldest queued message (header and a copy of the slice), if any.
    /// [`Self::try_borrow`] reads it in place instead.
    pub fn try_recv(&self) -> Result<Option<(H, Vec<T>)>, SdkError> {
        Ok(self.try_borrow()?.map(|s| {
            self.counters.add_copied(std::mem::size_of_val(s.items()));
            (*s.header(), s.items().to_vec())
        }))
    }

    /// Takes the oldest queued message, if any, as a view of the shared-memory sample: no
    /// copy; the writer cannot reuse the sample until the view is dropped.
    pub fn try_borrow(&self) -> Result<Option<SliceSample<T, H>>, SdkError> {
        let sample = self
            .subscriber
            .receive()
            .map_err(|e| SdkError::transport(&format!("receive on {}", self.port), e))?;
        if sample.is_some() {
            self.counters.msgs_in.set(self.counters.msgs_in.get() + 1);
        }
        Ok(sample.map(|sample| SliceSample { sample }))
    }
}

/// A received slice message, read in place in shared memory.
pub struct SliceSample<T: Debug + ZeroCopySend + Copy + 'static, H: ZeroCopySend + 'static> {
    sample: iceoryx2::sample::Sample<Svc, [T], H>,
}

impl<T: Debug + ZeroCopySend + Copy + 'static, H: ZeroCopySend + 'static> SliceSample<T, H> {
    /// The user header.
    pub fn header(&self) -> &H {
        self.sample.user_header()
    }

    /// The items, in the shared-memory segment.
    pub fn items(&self) -> &[T] {
        self.sample.payload()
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

/// A writer that can hand its history to readers that joined late.
pub trait Refresh {
    /// Connects new readers and delivers the history.
    fn refresh(&self);
    /// The writer as something to sleep on (fires when a reader joins).
    fn as_wakeable(&self) -> &dyn Wakeable;
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Refresh for Output<T> {
    fn refresh(&self) {
        Output::refresh(self)
    }
    fn as_wakeable(&self) -> &dyn Wakeable {
        self
    }
}

impl<
        T: Debug + ZeroCopySend + Copy + 'static,
        H: Debug + ZeroCopySend + Copy + Default + 'static,
    > Refresh for SliceOutput<T, H>
{
    fn refresh(&self) {
        SliceOutput::refresh(self)
    }
    fn as_wakeable(&self) -> &dyn Wakeable {
        self
    }
}
