//! Taps and plugs: readers of any of the graph's standard topics that take each message as
//! its bytes, and writers that send them, for a listener that treats every topic alike (the
//! launcher's recorder) and for a stand-in that plays recorded messages back (replay). A tap joins like
//! any reader (the writer waits for it and hands it the history) and never slows the writer:
//! the topics overflow safely, and a tap that falls behind says so ([`Drained::full`]).

use std::fmt::Debug;
use std::rc::Rc;

use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError as OpenError;
use vtt_schemas::layout::{bytes_of, values_from, Layout, WireLayout};
use vtt_schemas::*;

use crate::ports::{announce, Counters};
use crate::transport::{self, Svc};
use crate::{Output, Qos, SdkError, SliceOutput};

/// What a tap's messages are: items of `item`, after a header of `header` for a slice topic.
#[derive(Debug, Clone)]
pub struct TopicLayout {
    /// The message type, or the item type of a slice.
    pub item: Layout,
    /// The slice's user header, before its items in each message's bytes.
    pub header: Option<Layout>,
}

/// What one [`Tap::drain`] took.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Drained {
    /// Messages taken.
    pub messages: usize,
    /// True when the tap's buffer was full: the writer may have overwritten messages the tap
    /// had not taken yet (iceoryx2 does not tell; a drop can only happen to a full buffer).
    pub full: bool,
}

/// A byte reader of one topic.
pub struct Tap {
    reader: Box<dyn Drain>,
    layout: TopicLayout,
    qos: Qos,
}

trait Drain {
    fn drain(&self, each: &mut dyn FnMut(&[u8])) -> Result<usize, SdkError>;
}

/// A subscriber of a terrain mesh topic (items `T`).
type MeshSubscriber<T> = Subscriber<Svc, [T], TerrainMeshHeader>;

struct One<T: Debug + ZeroCopySend + 'static>(Subscriber<Svc, T, ()>);
struct Slice<T: Debug + ZeroCopySend + 'static, H: Debug + ZeroCopySend + 'static>(
    Subscriber<Svc, [T], H>,
);

fn receive_err(e: impl Debug) -> SdkError {
    SdkError::transport("tap receive", e)
}

impl<T: Debug + ZeroCopySend + WireLayout + Copy + 'static> Drain for One<T> {
    fn drain(&self, each: &mut dyn FnMut(&[u8])) -> Result<usize, SdkError> {
        let mut n = 0;
        while let Some(s) = self.0.receive().map_err(receive_err)? {
            each(bytes_of(std::slice::from_ref(s.payload())));
            n += 1;
        }
        Ok(n)
    }
}

impl<T, H> Drain for Slice<T, H>
where
    T: Debug + ZeroCopySend + WireLayout + Copy + 'static,
    H: Debug + ZeroCopySend + WireLayout + Copy + 'static,
{
    fn drain(&self, each: &mut dyn FnMut(&[u8])) -> Result<usize, SdkError> {
        let mut n = 0;
        while let Some(s) = self.0.receive().map_err(receive_err)? {
            let mut bytes = bytes_of(std::slice::from_ref(s.user_header())).to_vec();
            bytes.extend_from_slice(bytes_of(s.payload()));
            each(&bytes);
            n += 1;
        }
        Ok(n)
    }
}

/// The error of a topic that does not exist yet (its writer has not started), as `None`.
fn not_yet<F>(r: Result<F, OpenError>, service: &str) -> Result<Option<F>, SdkError> {
    match r {
        Ok(f) => Ok(Some(f)),
        Err(OpenError::DoesNotExist | OpenError::HangsInCreation) => Ok(None),
        Err(e) => Err(SdkError::transport(&format!("tap {service:?}"), e)),
    }
}

macro_rules! open_tap {
    ($node:expr, $service:expr, $payload:ty $(, $header:ty)?) => {{
        let builder = $node
            .service_builder(&transport::service_name($service)?)
            .publish_subscribe::<$payload>()
            $(.user_header::<$header>())?;
        not_yet(builder.open_with_attributes(&transport::schema_verifier()?), $service)?
            .map(|f| {
                let c = f.static_config();
                let qos = Qos { history: c.history_size(), buffer: c.subscriber_max_buffer_size() };
                let sub = f.subscriber_builder().create().map_err(|e| SdkError::transport("tap subscriber", e));
                sub.map(|s| (s, qos))
            })
            .transpose()?
    }};
}

/// The wire types a tap reads and a plug writes (a slice topic by its item type): the
/// graph's standard topics.
pub fn tapped_types() -> [&'static str; 7] {
    [
        wire_type_name::<SupportPolygon>(),
        wire_type_name::<StepRefusal>(),
        wire_type_name::<RobotState>(),
        wire_type_name::<TrajectoryFrame>(),
        wire_type_name::<PlanRequest>(),
        wire_type_name::<TerrainVertex>(),
        wire_type_name::<TerrainTriangle>(),
    ]
}

impl Tap {
    /// True when a tap reads topics of wire type `message`.
    pub fn reads(message: &str) -> bool {
        tapped_types().contains(&message)
    }

    /// Opens a tap on `service`, a topic of wire type `message` (for a slice topic, its item
    /// type); `None` while the topic does not exist yet, an error for a type it cannot read.
    pub fn open(node: &Node<Svc>, service: &str, message: &str) -> Result<Option<Tap>, SdkError> {
        fn one<T: Debug + ZeroCopySend + WireLayout + Copy + 'static>(
            s: Option<(Subscriber<Svc, T, ()>, Qos)>,
        ) -> Option<Tap> {
            let layout = TopicLayout {
                item: T::layout(),
                header: None,
            };
            s.map(|(s, qos)| Tap {
                reader: Box::new(One(s)),
                layout,
                qos,
            })
        }
        fn mesh<T: Debug + ZeroCopySend + WireLayout + Copy + 'static>(
            s: Option<(MeshSubscriber<T>, Qos)>,
        ) -> Option<Tap> {
            let header = Some(TerrainMeshHeader::layout());
            let layout = TopicLayout {
                item: T::layout(),
                header,
            };
            s.map(|(s, qos)| Tap {
                reader: Box::new(Slice(s)),
                layout,
                qos,
            })
        }
        let tap = match message {
            m if m == wire_type_name::<SupportPolygon>() => {
                one(open_tap!(node, service, SupportPolygon))
            }
            m if m == wire_type_name::<TrajectoryFrame>() => {
                one(open_tap!(node, service, TrajectoryFrame))
            }
            m if m == wire_type_name::<StepRefusal>() => one(open_tap!(node, service, StepRefusal)),
            m if m == wire_type_name::<RobotState>() => one(open_tap!(node, service, RobotState)),
            m if m == wire_type_name::<PlanRequest>() => one(open_tap!(node, service, PlanRequest)),
            m if m == wire_type_name::<TerrainVertex>() => {
                mesh(open_tap!(node, service, [TerrainVertex], TerrainMeshHeader))
            }
            m if m == wire_type_name::<TerrainTriangle>() => mesh(open_tap!(
                node,
                service,
                [TerrainTriangle],
                TerrainMeshHeader
            )),
            other => {
                return Err(SdkError::BadMessage {
                    port: service.into(),
                    reason: format!("a tap cannot read messages of type {other}"),
                })
            }
        };
        if tap.is_some() {
            announce(node, service)?;
        }
        Ok(tap)
    }

    /// The layout of its messages.
    pub fn layout(&self) -> &TopicLayout {
        &self.layout
    }

    /// The topic's history and buffer, as its writer created it.
    pub fn qos(&self) -> Qos {
        self.qos
    }

    /// Hands every queued message's bytes to `each`, oldest first.
    pub fn drain(&self, each: &mut dyn FnMut(&[u8])) -> Result<Drained, SdkError> {
        let messages = self.reader.drain(each)?;
        Ok(Drained {
            messages,
            full: messages >= self.qos.buffer,
        })
    }
}

/// A writer of one of the graph's standard topics from bytes laid out as a [`Tap`] takes
/// them: a replay's stand-in for the node that wrote them. Like any writer it waits, before
/// its first message, for the readers the graph connects to it, and keeps its messages
/// readable until dropped.
pub struct Plug {
    writer: Box<dyn SendBytes>,
}

trait SendBytes {
    fn send(&self, bytes: &[u8]) -> Result<(), SdkError>;
}

fn bad_bytes(port: &str, len: usize) -> SdkError {
    SdkError::BadMessage {
        port: port.into(),
        reason: format!("{len} bytes are not a whole message of the topic's type"),
    }
}

struct OneOut<T: Debug + ZeroCopySend + Copy + 'static>(Output<T>, String);
struct SliceOut<T: Debug + ZeroCopySend + Copy + 'static>(
    SliceOutput<T, TerrainMeshHeader>,
    String,
);

impl<T: Debug + ZeroCopySend + WireLayout + Copy + 'static> SendBytes for OneOut<T> {
    fn send(&self, bytes: &[u8]) -> Result<(), SdkError> {
        match values_from::<T>(bytes).as_deref() {
            Some([one]) => self.0.send(one),
            _ => Err(bad_bytes(&self.1, bytes.len())),
        }
    }
}

impl<T: Debug + ZeroCopySend + WireLayout + Copy + 'static> SendBytes for SliceOut<T> {
    fn send(&self, bytes: &[u8]) -> Result<(), SdkError> {
        let split = std::mem::size_of::<TerrainMeshHeader>().min(bytes.len());
        let (head, items) = bytes.split_at(split);
        let header = values_from::<TerrainMeshHeader>(head).and_then(|h| h.first().copied());
        match (header, values_from::<T>(items)) {
            (Some(h), Some(items)) => self.0.send(&h, &items),
            _ => Err(bad_bytes(&self.1, bytes.len())),
        }
    }
}

impl Plug {
    /// Opens (or creates) topic `service` of wire type `message` (a slice topic's item type)
    /// with `qos`, for `readers` readers.
    pub fn open(
        node: &Node<Svc>,
        service: &str,
        message: &str,
        qos: Qos,
        readers: usize,
    ) -> Result<Plug, SdkError> {
        let counters = Rc::new(Counters::default());
        let one = |w: Box<dyn SendBytes>| Ok(Plug { writer: w });
        let s = service.to_string();
        macro_rules! out {
            ($t:ty) => {
                one(Box::new(OneOut(
                    Output::<$t>::open(node, service, service, qos, readers, counters)?,
                    s,
                )))
            };
        }
        macro_rules! mesh {
            ($t:ty) => {
                one(Box::new(SliceOut(
                    SliceOutput::<$t, TerrainMeshHeader>::open(
                        node, service, service, qos, readers, counters,
                    )?,
                    s,
                )))
            };
        }
        match message {
            m if m == wire_type_name::<SupportPolygon>() => out!(SupportPolygon),
            m if m == wire_type_name::<TrajectoryFrame>() => out!(TrajectoryFrame),
            m if m == wire_type_name::<StepRefusal>() => out!(StepRefusal),
            m if m == wire_type_name::<RobotState>() => out!(RobotState),
            m if m == wire_type_name::<PlanRequest>() => out!(PlanRequest),
            m if m == wire_type_name::<TerrainVertex>() => mesh!(TerrainVertex),
            m if m == wire_type_name::<TerrainTriangle>() => mesh!(TerrainTriangle),
            other => Err(SdkError::BadMessage {
                port: service.into(),
                reason: format!("cannot write messages of type {other}"),
            }),
        }
    }

    /// Sends one message given as its bytes.
    pub fn send(&self, bytes: &[u8]) -> Result<(), SdkError> {
        self.writer.send(bytes)
    }
}
