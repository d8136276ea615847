//! The event loop of a node: one WaitSet for the whole loop, waking on data at any of its
//! inputs, on a stop request (the launcher's stop event, SIGINT, SIGTERM) and on a timeout.

use std::time::Duration;

use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;

use crate::context::drain;
use crate::ports::Wakeable;
use crate::transport::Svc;
use crate::{NodeContext, SdkError};

/// What woke the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Event {
    /// Input `inputs[i]` may have data: drain it (`try_recv` until `None`).
    Data(usize),
    /// `timeout` passed without data or stop.
    Timeout,
    /// The node was asked to stop; the loop ends after this event.
    Stop,
}

/// What the loop does after an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Wait for the next event.
    Continue,
    /// End the loop.
    Break,
}

impl NodeContext {
    /// Runs `on_event` for every event on `inputs` until it returns [`Flow::Break`], it fails,
    /// or after [`Event::Stop`]. The loop starts with one [`Event::Data`] per input (data may
    /// be queued from before), then sleeps until something happens; with `timeout`, an
    /// [`Event::Timeout`] comes after each quiet `timeout`. The handler's error type is any
    /// that an [`SdkError`] converts into.
    pub fn events<E: From<SdkError>>(
        &self,
        inputs: &[&dyn Wakeable],
        timeout: Option<Duration>,
        mut on_event: impl FnMut(Event) -> Result<Flow, E>,
    ) -> Result<(), E> {
        if self.stop_latched() {
            return on_event(Event::Stop).map(|_| ());
        }
        let waitset = WaitSetBuilder::new()
            .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
            .create::<Svc>()
            .map_err(|e| SdkError::transport("create waitset", e))?;
        let control = waitset
            .attach_notification(self.control_listener())
            .map_err(|e| SdkError::transport("attach control", e))?;
        let mut guards = Vec::with_capacity(inputs.len());
        for i in inputs {
            let g = waitset.attach_notification(i.listener());
            guards.push(g.map_err(|e| SdkError::transport(&format!("attach {}", i.port()), e))?);
        }
        // Notifications from before the loop are covered by the first Data events; drained
        // first, so that anything sent after this point still wakes the loop.
        for i in inputs {
            drain(i.listener());
        }
        let mut pending: Vec<Event> = (0..inputs.len()).map(Event::Data).collect();
        loop {
            for e in pending.drain(..) {
                if on_event(e)? == Flow::Break || e == Event::Stop {
                    return Ok(());
                }
            }
            let mut stop = false;
            let on_wake = |id: WaitSetAttachmentId<Svc>| {
                stop |= id.has_event_from(&control) && drain(self.control_listener());
                for (k, (g, i)) in guards.iter().zip(inputs).enumerate() {
                    if id.has_event_from(g) {
                        drain(i.listener());
                        pending.push(Event::Data(k));
                    }
                }
                CallbackProgression::Continue
            };
            let result = match timeout {
                Some(t) => waitset.wait_and_process_once_with_timeout(on_wake, t),
                None => waitset.wait_and_process_once(on_wake),
            }
            .map_err(|e| SdkError::transport("wait", e))?;
            if stop
                || matches!(
                    result,
                    WaitSetRunResult::TerminationRequest | WaitSetRunResult::Interrupt
                )
            {
                self.latch_stop();
                pending = vec![Event::Stop];
            } else if pending.is_empty() {
                pending.push(Event::Timeout);
            }
        }
    }

    /// Runs `poll` on every event on `inputs` (as [`Self::events`]) until it gives a value,
    /// and returns that value; a stop before then is [`SdkError::StopRequested`], and `poll`
    /// sees [`Event::Stop`] first (to keep what came).
    pub fn wait_for<T, E: From<SdkError>>(
        &self,
        inputs: &[&dyn Wakeable],
        timeout: Option<Duration>,
        mut poll: impl FnMut(Event) -> Result<Option<T>, E>,
    ) -> Result<T, E> {
        let mut found = None;
        self.events(inputs, timeout, |event| {
            found = poll(event)?;
            Ok::<Flow, E>(match found.is_some() {
                true => Flow::Break,
                false => Flow::Continue,
            })
        })?;
        found.ok_or_else(|| SdkError::StopRequested.into())
    }
}
