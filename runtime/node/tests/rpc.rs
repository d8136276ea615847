//! Request-response without the launcher: a statics client and a server in two threads of
//! this process, each its own iceoryx2 node. Every answer must reach the question it answers,
//! also when the question is asked before the server exists, and a stop ends the server.

mod common;

use std::thread;
use std::time::Duration;

use vtt_node::statics::{StaticsClient, PORT};
use vtt_node::SdkError;
use vtt_schemas::{StaticsRequest, StaticsResponse};

/// Runs a server on `ns` in a thread, after `delay`, until stopped; returns how many
/// requests it answered. It answers `mu` doubled, so each answer shows its question.
fn spawn_server(ns: &common::Names, delay: Duration) -> thread::JoinHandle<u64> {
    let ns = ns.clone();
    thread::spawn(move || {
        thread::sleep(delay);
        let ctx = common::node(&ns, "server", PORT, false);
        let server = ctx.server::<StaticsRequest, StaticsResponse>(PORT).unwrap();
        let mut served = 0;
        server
            .serve(&ctx, |req| {
                served += 1;
                StaticsResponse {
                    request_id: req.request_id,
                    max_friction_ratio: 2.0 * req.mu,
                    ..Default::default()
                }
            })
            .unwrap();
        served
    })
}

fn ask(client: &mut StaticsClient, ctx: &vtt_node::NodeContext, mu: f64) -> Result<f64, SdkError> {
    let req = StaticsRequest {
        mu,
        ..Default::default()
    };
    Ok(client.ask(ctx, req)?.max_friction_ratio)
}

#[test]
fn every_answer_reaches_its_own_question() {
    let namespace = common::namespace("rpc");
    let ns = &namespace.0;
    let server = spawn_server(ns, Duration::ZERO);
    let ctx = common::node(ns, "client", PORT, true);
    let mut client = StaticsClient::open(&ctx, Duration::from_secs(5)).unwrap();
    for k in 0..1000 {
        let mu = k as f64 * 1e-3;
        assert_eq!(ask(&mut client, &ctx, mu).unwrap(), 2.0 * mu, "request {k}");
    }
    common::request_stop(ns);
    assert_eq!(server.join().unwrap(), 1000);
}

#[test]
fn a_question_asked_before_the_server_starts_is_answered_when_it_does() {
    let namespace = common::namespace("rpc-late");
    let ns = &namespace.0;
    let ctx = common::node(ns, "client", PORT, true);
    let mut client = StaticsClient::open(&ctx, Duration::from_secs(5)).unwrap();
    let server = spawn_server(ns, Duration::from_millis(300));
    assert_eq!(ask(&mut client, &ctx, 0.25).unwrap(), 0.5);
    common::request_stop(ns);
    assert_eq!(server.join().unwrap(), 1);
}
