//! Publish-subscribe ports declared once. A [`Topic`] constant holds a port's name, message
//! type, QoS and doc; the same constant declares the port in a descriptor ([`Topic::decl`])
//! and opens it ([`NodeContext::open_output`], [`NodeContext::open_input`]), so the producer
//! and every consumer cannot disagree. The graph's standard topics are here; a plugin's own
//! are constants in the plugin.

use std::fmt::Debug;
use std::marker::PhantomData;

use iceoryx2::prelude::ZeroCopySend;
use vtt_schemas::{wire_type_name, RobotState, StepRefusal, SupportPolygon, TrajectoryFrame};

use crate::{Input, NodeContext, Output, PortDecl, Qos, SdkError};

/// A topic of messages of type `T`.
pub struct Topic<T> {
    /// Port name.
    pub name: &'static str,
    /// History and buffer.
    pub qos: Qos,
    /// What it carries, for `vtt plugins`.
    pub doc: &'static str,
    message: PhantomData<fn() -> T>,
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Topic<T> {
    /// A topic named `name`.
    pub const fn new(name: &'static str, qos: Qos, doc: &'static str) -> Self {
        Self {
            name,
            qos,
            doc,
            message: PhantomData,
        }
    }

    /// Its declaration, for a descriptor's inputs or outputs.
    pub fn decl(&self) -> PortDecl {
        PortDecl::topic(self.name, wire_type_name::<T>(), self.doc)
    }
}

/// Every polygon of the planner's tree, as it is added.
pub const TREE: Topic<SupportPolygon> =
    Topic::new("tree", Qos::STREAM, "every polygon as it is added");
/// The planner's sequence S, start first.
pub const SEQUENCE: Topic<SupportPolygon> =
    Topic::new("sequence", Qos::STREAM, "the sequence S, start first");
/// MPT's refusals of steps it cannot make, to the planner (which answers with a new sequence).
pub const REFUSAL: Topic<StepRefusal> = Topic::new(
    "refusal",
    Qos::STREAM,
    "steps MPT cannot make, each answered by a new sequence",
);
/// MPT's trajectory frames, step by step (the last one marked).
pub const TRAJECTORY: Topic<TrajectoryFrame> =
    Topic::new("trajectory", Qos::STREAM, "trajectory frames, step by step");

/// The executed robot, from the executor ([`RobotState`]).
pub const STATE: Topic<RobotState> = Topic::new(
    "state",
    Qos {
        history: 1,
        buffer: 64,
    },
    "the robot as executed: step, stance, terrain version, pose",
);

impl NodeContext {
    /// Opens the writer of `topic`.
    pub fn open_output<T: Debug + ZeroCopySend + Copy + 'static>(
        &self,
        topic: &Topic<T>,
    ) -> Result<Output<T>, SdkError> {
        self.output(topic.name, topic.qos)
    }

    /// Opens a reader of `topic`.
    pub fn open_input<T: Debug + ZeroCopySend + Copy + 'static>(
        &self,
        topic: &Topic<T>,
    ) -> Result<Input<T>, SdkError> {
        self.input(topic.name, topic.qos)
    }

    /// Opens a reader of `topic` when the graph connects that input ([`PortDecl::optional`]),
    /// `None` when it does not.
    pub fn open_optional_input<T: Debug + ZeroCopySend + Copy + 'static>(
        &self,
        topic: &Topic<T>,
    ) -> Result<Option<Input<T>>, SdkError> {
        match self.spec().inputs.contains_key(topic.name) {
            true => self.open_input(topic).map(Some),
            false => Ok(None),
        }
    }
}
