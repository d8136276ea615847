//! Taps and plugs on real iceoryx2 topics, without the launcher: a tap takes a topic's
//! messages as their bytes and says when its buffer was full; a plug sends bytes that a typed
//! reader gets back as the values they were.

mod common;

use vtt_node::tap::{Plug, Tap};
use vtt_node::{transport, Qos};
use vtt_schemas::layout::{bytes_of, values_from};
use vtt_schemas::{wire_type_name, SupportPolygon, TerrainMeshHeader, TerrainVertex};

const SMALL: Qos = Qos {
    history: 1,
    buffer: 4,
};

fn polygon(id: u32) -> SupportPolygon {
    SupportPolygon {
        id,
        planner_s: f64::from(id) * 0.5,
        ..Default::default()
    }
}

#[test]
fn a_tap_takes_every_message_as_bytes_and_says_when_its_buffer_filled() {
    let ns = common::namespace("tap");
    let node = transport::create_node(&ns.0.prefix, &ns.0.root, "tap").unwrap();
    let kind = wire_type_name::<SupportPolygon>();
    assert!(
        Tap::open(&node, "test/poly", kind).unwrap().is_none(),
        "no topic yet"
    );
    let writer = common::node(&ns.0, "writer", "poly", false);
    let output = writer.output::<SupportPolygon>("poly", SMALL).unwrap();
    let tap = Tap::open(&node, "test/poly", kind)
        .unwrap()
        .expect("the topic exists");
    assert_eq!(tap.qos(), SMALL);
    assert_eq!(tap.layout().item.size, size_of::<SupportPolygon>());
    (0..10).for_each(|id| output.send(&polygon(id)).unwrap());
    let mut ids = Vec::new();
    let drained = tap
        .drain(&mut |b| ids.push(values_from::<SupportPolygon>(b).unwrap()[0].id))
        .unwrap();
    assert_eq!(ids, [6, 7, 8, 9], "the oldest were overwritten");
    assert!(drained.full, "a full buffer is reported");
    (10..12).for_each(|id| output.send(&polygon(id)).unwrap());
    let drained = tap.drain(&mut |_| {}).unwrap();
    assert_eq!((drained.messages, drained.full), (2, false));
    let wrong = Tap::open(&node, "test/poly", wire_type_name::<TerrainVertex>());
    assert!(
        wrong.is_err(),
        "a tap of another type cannot open the topic"
    );
}

#[test]
fn a_plug_sends_bytes_that_a_typed_reader_gets_back() {
    let ns = common::namespace("plug");
    let node = transport::create_node(&ns.0.prefix, &ns.0.root, "plug").unwrap();
    let reader = common::node(&ns.0, "reader", "mesh", true);
    let input = reader
        .slice_input::<TerrainVertex, TerrainMeshHeader>("mesh", Qos::LATEST)
        .unwrap();
    let kind = wire_type_name::<TerrainVertex>();
    let plug = Plug::open(&node, "test/mesh", kind, Qos::LATEST, 1).unwrap();
    let header = TerrainMeshHeader {
        vertex_count: 3,
        mu: 0.5,
        ..Default::default()
    };
    let items: Vec<TerrainVertex> = (0..3)
        .map(|i| TerrainVertex {
            p: [f64::from(i), -1.5, 2.25],
        })
        .collect();
    let mut bytes = bytes_of(std::slice::from_ref(&header)).to_vec();
    bytes.extend_from_slice(bytes_of(&items));
    assert!(
        plug.send(&bytes[..bytes.len() - 1]).is_err(),
        "a cut message is refused"
    );
    plug.send(&bytes).unwrap();
    let (h, got) = input.try_recv().unwrap().expect("the message arrived");
    assert_eq!((h.vertex_count, h.mu), (3, 0.5));
    assert_eq!(
        got.iter().map(|v| v.p).collect::<Vec<_>>(),
        items.iter().map(|v| v.p).collect::<Vec<_>>()
    );
}
