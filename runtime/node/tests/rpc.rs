//! Request-response without the launcher: a statics client and a server in two threads of
//! this process, each its own iceoryx2 node. Every answer must reach the question it answers,
//! also when the question is asked before the server exists, and a stop ends the server.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread;
use std::time::{Duration, Instant};

use vtt_node::statics::{StaticsClient, BATCH_PORT, PORT};
use vtt_node::SdkError;
use vtt_schemas::{
    StaticsBatchRequest, StaticsBatchResponse, StaticsRequest, StaticsResponse,
    STATICS_BATCH_CAPACITY,
};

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

/// The answer the test servers give: `mu` doubled, so each answer shows its question.
fn doubled(req: &StaticsRequest) -> StaticsResponse {
    StaticsResponse {
        request_id: req.request_id,
        max_friction_ratio: 2.0 * req.mu,
        ..Default::default()
    }
}

/// A server of both statics ports on `ns` in a thread, until stopped; returns the batches
/// it answered. It sets `arrived` when the first batch arrives.
fn spawn_batch_server(ns: &common::Names, arrived: Arc<AtomicBool>) -> thread::JoinHandle<u64> {
    let ns = ns.clone();
    thread::spawn(move || {
        let ctx = common::node_with(&ns, "server", &[PORT, BATCH_PORT], false);
        let single = ctx.server::<StaticsRequest, StaticsResponse>(PORT).unwrap();
        let batch = ctx
            .server::<StaticsBatchRequest, StaticsBatchResponse>(BATCH_PORT)
            .unwrap();
        let batches = std::cell::Cell::new(0);
        let one = single.with(doubled);
        let many = batch.with(|b| {
            arrived.store(true, Ordering::SeqCst);
            batches.set(batches.get() + 1);
            // Slow enough that a pipelining client overlaps its own work with this.
            thread::sleep(Duration::from_millis(2));
            let mut r = StaticsBatchResponse {
                batch_id: b.batch_id,
                count: b.count,
                ..Default::default()
            };
            for i in 0..b.count as usize {
                r.items[i] = doubled(&b.items[i]);
            }
            r
        });
        vtt_node::serve_all(&ctx, &[&one, &many]).unwrap();
        batches.get()
    })
}

#[test]
fn batched_answers_come_back_in_order_each_to_its_question() {
    let namespace = common::namespace("rpc-batch");
    let ns = &namespace.0;
    let arrived = Arc::new(AtomicBool::new(false));
    let server = spawn_batch_server(ns, arrived.clone());
    let ctx = common::node_with(ns, "client", &[PORT, BATCH_PORT], true);
    let mut client = StaticsClient::open(&ctx, Duration::from_secs(5)).unwrap();
    // One answered question first: the server is serving before the batches are sent.
    assert_eq!(ask(&mut client, &ctx, 0.5).unwrap(), 1.0);
    let n = 10 * STATICS_BATCH_CAPACITY + 7;
    let reqs: Vec<StaticsRequest> = (0..n)
        .map(|k| StaticsRequest {
            mu: k as f64 * 1e-3,
            ..Default::default()
        })
        .collect();
    // The client's own work waits (up to a generous bound, for a busy machine) for the server
    // to receive a batch: only a client that sent before working sees one arrive meanwhile.
    let mut seen_meanwhile = false;
    let answers = client
        .ask_many_while(&ctx, &reqs, &mut || {
            let until = Instant::now() + Duration::from_secs(20);
            while !arrived.load(Ordering::SeqCst) && Instant::now() < until {
                thread::sleep(Duration::from_millis(1));
            }
            seen_meanwhile = arrived.load(Ordering::SeqCst);
        })
        .unwrap();
    assert_eq!(answers.len(), n);
    for (k, (q, a)) in reqs.iter().zip(&answers).enumerate() {
        assert_eq!(a.max_friction_ratio, 2.0 * q.mu, "pose {k}");
    }
    // Ids run on across calls: a single question after the batches is answered as its own.
    assert_eq!(ask(&mut client, &ctx, 0.125).unwrap(), 0.25);
    assert_eq!(client.round_trips(), 1 + 11 + 1);
    common::request_stop(ns);
    assert_eq!(server.join().unwrap(), 11);
    assert!(
        seen_meanwhile,
        "the first batch reached the server while the client worked"
    );
}

#[test]
fn a_client_without_the_batch_port_asks_one_by_one() {
    let namespace = common::namespace("rpc-nobatch");
    let ns = &namespace.0;
    let server = spawn_batch_server(ns, Arc::new(AtomicBool::new(false)));
    let ctx = common::node(ns, "client", PORT, true);
    let client = StaticsClient::open(&ctx, Duration::from_secs(5)).unwrap();
    let reqs: Vec<StaticsRequest> = (0..5)
        .map(|k| StaticsRequest {
            mu: k as f64,
            ..Default::default()
        })
        .collect();
    let answers = client.ask_many(&ctx, &reqs).unwrap();
    let got: Vec<f64> = answers.iter().map(|a| a.max_friction_ratio).collect();
    assert_eq!(got, [0.0, 2.0, 4.0, 6.0, 8.0]);
    assert_eq!(client.round_trips(), 5);
    common::request_stop(ns);
    assert_eq!(server.join().unwrap(), 0);
}
