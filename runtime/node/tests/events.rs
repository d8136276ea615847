//! The event loop (`NodeContext::events`) without the launcher: data queued before the loop,
//! data that arrives during it, a quiet input's timeout, and a stop request as an event.
//! Real iceoryx2 nodes in one process.

mod common;

use std::time::{Duration, Instant};

use vtt_node::{Event, Flow, Qos, SdkError};
use vtt_schemas::SupportPolygon;

fn polygon(id: u32) -> SupportPolygon {
    SupportPolygon {
        id,
        ..Default::default()
    }
}

#[test]
fn queued_data_comes_first_then_new_data_then_a_timeout() {
    let p = common::pair("events", "mesh");
    let input = p
        .reader
        .input::<SupportPolygon>("mesh", Qos::STREAM)
        .unwrap();
    let output = p
        .writer
        .output::<SupportPolygon>("mesh", Qos::STREAM)
        .unwrap();
    for id in 0..3 {
        output.send(&polygon(id)).unwrap();
    }
    let (mut seen, mut events) = (Vec::new(), Vec::new());
    let quiet = Duration::from_millis(50);
    let started = Instant::now();
    p.reader
        .events(&[&input], Some(quiet), |e| -> Result<Flow, SdkError> {
            events.push(e);
            while let Some(m) = input.try_recv()? {
                seen.push(m.id);
            }
            match (e, seen.len()) {
                // The first quiet spell: send one more, which must wake the loop.
                (Event::Timeout, 3) => output.send(&polygon(3))?,
                (Event::Timeout, _) => return Ok(Flow::Break),
                _ => {}
            }
            Ok(Flow::Continue)
        })
        .unwrap();
    assert_eq!(seen, [0, 1, 2, 3]);
    assert_eq!(
        events,
        [
            Event::Data(0),
            Event::Timeout,
            Event::Data(0),
            Event::Timeout
        ]
    );
    assert!(
        started.elapsed() >= 2 * quiet,
        "two quiet spells were waited"
    );
}

#[test]
fn a_stop_request_is_the_last_event() {
    let p = common::pair("stop", "mesh");
    let input = p
        .reader
        .input::<SupportPolygon>("mesh", Qos::STREAM)
        .unwrap();
    let mut events = Vec::new();
    p.reader
        .events(&[&input], Some(Duration::from_millis(20)), |e| {
            events.push(e);
            if e == Event::Timeout {
                common::request_stop(&p.namespace.0);
            }
            Ok::<_, SdkError>(Flow::Continue)
        })
        .unwrap();
    assert_eq!(events, [Event::Data(0), Event::Timeout, Event::Stop]);
    assert!(p.reader.stop_requested(), "the stop is remembered");
    let mut after = Vec::new();
    p.reader
        .events(&[&input], None, |e| {
            after.push(e);
            Ok::<_, SdkError>(Flow::Continue)
        })
        .unwrap();
    assert_eq!(
        after,
        [Event::Stop],
        "a loop started after a stop ends at once"
    );
}
