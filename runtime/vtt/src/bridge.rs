//! The launcher's link to the other hosts of a split graph (`vtt launch --host NAME`).
//!
//! Each host's launcher opens one Zenoh peer session on its `[hosts.<name>]` endpoints
//! (multicast and gossip scouting off: it meets only the endpoints the graph names) and a
//! thread with its own iceoryx2 node:
//! - a topic this host writes and another reads is tapped ([`Tap`], counted as one more
//!   reader, so the writer waits for it) and each message is put on the Zenoh key
//!   `vtt/<graph>/topic/<service>` (reliable, congestion control `block`: nothing dropped,
//!   in order per topic), its history and buffer in the attachment; a tap starts to drain
//!   only once the key has a subscriber on the other side;
//! - a topic another host writes and this one reads is written into this host's shared
//!   memory by a [`Plug`] with the writer's history and buffer, for this host's readers;
//! - each host holds the liveliness token `vtt/<graph>/host/<name>` and puts its state
//!   (`done`, `failed: <why>`) on `vtt/<graph>/status/<name>`; a token that goes away before
//!   its host said `done` is a lost host (a killed process closes its TCP link at once; a cut
//!   link is noticed within the lease, 1 s).
//!
//! Shared memory ends at the host: every message that crosses is copied once into a Zenoh
//! buffer on the sending side and once into shared memory on the receiving side.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use serde::Serialize;
use vtt_node::tap::{Plug, Tap};
use vtt_node::{transport, Qos};
use zenoh::handlers::{FifoChannel, FifoChannelHandler};
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::sample::{Sample, SampleKind};
use zenoh::{Session, Wait};

use crate::background::Background;
use crate::check::CheckedGraph;
use crate::graph::HostConfig;
use crate::hosts::{crossings, host_of, Crossing};

/// Link lease, milliseconds: a host whose link is silent this long is lost.
const LEASE_MS: u64 = 1000;
/// Messages a received topic may queue in the bridge before Zenoh holds the sender back.
const RECEIVE_QUEUE: usize = 1 << 16;
/// Sleep of the bridge thread when it found nothing to carry.
const IDLE: Duration = Duration::from_millis(1);

/// This host's part of a split graph.
#[derive(Debug, Clone)]
pub struct Part {
    /// This host.
    pub host: String,
    /// Its `[hosts.<name>]`.
    pub config: HostConfig,
    /// Ids of the nodes it runs.
    pub local: BTreeSet<String>,
    /// The other hosts.
    pub peers: Vec<String>,
    /// Topics it writes that others read.
    pub sends: Vec<Crossing>,
    /// Topics others write that it reads.
    pub receives: Vec<Crossing>,
    /// The key prefix of the graph (`vtt/<graph name>`).
    pub key: String,
}

impl Part {
    /// Host `host`'s part of `cg`; an error names an unknown host.
    pub fn of(cg: &CheckedGraph, host: &str) -> Result<Part, String> {
        let hosts = &cg.graph.file.hosts;
        let mut config = hosts.get(host).cloned().ok_or_else(|| {
            let known: Vec<&str> = hosts.keys().map(String::as_str).collect();
            format!(
                "--host {host}: the graph has no [hosts.{host}] (hosts: {})",
                known.join(", ")
            )
        })?;
        if let Some(tls) = &mut config.tls {
            let dir = cg.graph.dir();
            for path in [&mut tls.ca, &mut tls.cert, &mut tls.key] {
                *path = dir.join(&*path).display().to_string();
            }
        }
        let local = (cg.nodes.iter())
            .filter(|n| host_of(hosts, n) == Some(host))
            .map(|n| n.entry.id.clone())
            .collect();
        let all = crossings(cg);
        let stem = cg
            .graph
            .path
            .file_stem()
            .unwrap_or_default()
            .to_string_lossy();
        let name: String = (stem.chars())
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        Ok(Part {
            host: host.into(),
            config,
            local,
            peers: hosts.keys().filter(|h| *h != host).cloned().collect(),
            sends: all.iter().filter(|c| c.from == host).cloned().collect(),
            receives: all.into_iter().filter(|c| c.to.contains(host)).collect(),
            key: format!("vtt/{name}"),
        })
    }

    /// Readers of service `svc` on this host, counting the bridge's tap when it crosses.
    pub fn readers(&self, cg: &CheckedGraph, svc: &str) -> usize {
        let local: usize = (cg.nodes.iter())
            .filter(|n| self.local.contains(&n.entry.id))
            .map(|n| n.inputs.values().filter(|v| *v == svc).count())
            .sum();
        local + usize::from(self.sends.iter().any(|c| c.service == svc))
    }

    /// The topics `peer` carried to or from this host.
    fn carried_by(&self, peer: &str) -> Vec<String> {
        (self.sends.iter().filter(|c| c.to.contains(peer)))
            .chain(self.receives.iter().filter(|c| c.from == peer))
            .map(|c| c.service.clone())
            .collect()
    }
}

/// What the bridge carried (in `summary.json` as `bridge`).
#[derive(Debug, Clone, Default, Serialize)]
pub struct BridgeReport {
    /// This host.
    pub host: String,
    /// Messages sent to other hosts, per service.
    pub sent: BTreeMap<String, u64>,
    /// Messages received from other hosts, per service.
    pub received: BTreeMap<String, u64>,
    /// Bytes sent and received.
    pub bytes: u64,
    /// Per received service, each message's time from the sender's tap to this host's
    /// shared memory, milliseconds (the hosts' clocks must agree: one machine, or NTP).
    #[serde(serialize_with = "latency_summary")]
    pub latency_ms: BTreeMap<String, Vec<f64>>,
    /// Why the bridge stopped early, if it did.
    pub error: Option<String>,
}

/// The latencies as `{service: {messages, p50, p99, max}}`.
fn latency_summary<S: serde::Serializer>(
    all: &BTreeMap<String, Vec<f64>>,
    s: S,
) -> Result<S::Ok, S::Error> {
    let at = |v: &[f64], q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    let summary: BTreeMap<&String, serde_json::Value> = (all.iter())
        .filter(|(_, v)| !v.is_empty())
        .map(|(k, v)| {
            let mut v = v.clone();
            v.sort_by(f64::total_cmp);
            let j = serde_json::json!({"messages": v.len(), "p50": at(&v, 0.5), "p99": at(&v, 0.99), "max": at(&v, 1.0)});
            (k, j)
        })
        .collect();
    summary.serialize(s)
}

/// What the other hosts said, as Zenoh's callbacks saw it.
#[derive(Debug, Default)]
struct Peers {
    up: BTreeSet<String>,
    done: BTreeSet<String>,
    /// The first lost or failed host, with the reason.
    trouble: Option<String>,
}

/// A running bridge.
pub struct Bridge {
    part: Part,
    session: Session,
    peers: Arc<Mutex<Peers>>,
    _token: zenoh::liveliness::LivelinessToken,
    _watch: (Subscriber<()>, Subscriber<()>),
    thread: Background<BridgeReport>,
}

fn zerr(what: &str) -> impl Fn(zenoh::Error) -> String + '_ {
    move |e| format!("zenoh: {what}: {e}")
}

/// The session's configuration: a peer on this host's endpoints, nothing discovered; with
/// `tls`, mutual TLS on its `tls/` endpoints.
fn config(h: &HostConfig) -> Result<zenoh::Config, String> {
    let mut c = zenoh::Config::default();
    let json = |v: &Vec<String>| serde_json::to_string(v).unwrap_or_default();
    let lease = LEASE_MS.to_string();
    let mut entries = vec![
        ("mode", "\"peer\"".to_string()),
        ("listen/endpoints", json(&h.listen)),
        ("connect/endpoints", json(&h.connect)),
        // Retry a connect in the background until the other host listens.
        (
            "connect/retry",
            "{period_init_ms: 100, period_max_ms: 1000, period_increase_factor: 2}".into(),
        ),
        ("scouting/multicast/enabled", "false".into()),
        ("scouting/gossip/enabled", "false".into()),
        ("transport/link/tx/lease", lease),
        ("transport/link/tx/keep_alive", "4".into()),
    ];
    if let Some(t) = &h.tls {
        let quoted = |p: &str| serde_json::to_string(p).unwrap_or_default();
        entries.extend([
            ("transport/link/tls/root_ca_certificate", quoted(&t.ca)),
            ("transport/link/tls/listen_certificate", quoted(&t.cert)),
            ("transport/link/tls/listen_private_key", quoted(&t.key)),
            ("transport/link/tls/connect_certificate", quoted(&t.cert)),
            ("transport/link/tls/connect_private_key", quoted(&t.key)),
            ("transport/link/tls/enable_mtls", "true".into()),
        ]);
    }
    for (k, v) in entries {
        c.insert_json5(k, &v)
            .map_err(|e| format!("zenoh config {k} = {v}: {e}"))?;
    }
    Ok(c)
}

impl Bridge {
    /// Opens the session and the Zenoh side of every crossing topic, then starts carrying
    /// them between Zenoh and the launch namespace (`prefix`, `root`).
    pub fn start(prefix: &str, root: &str, part: Part, cg: &CheckedGraph) -> Result<Self, String> {
        let session = zenoh::open(config(&part.config)?).wait().map_err(|e| {
            format!(
                "host {}: cannot open its Zenoh session on {:?}: {e}",
                part.host, part.config.listen
            )
        })?;
        let peers = Arc::new(Mutex::new(Peers::default()));
        let watch = watch_peers(&session, &part, &peers)?;
        let links = Links::declare(&session, &part, cg)?;
        let token = (session.liveliness())
            .declare_token(format!("{}/host/{}", part.key, part.host))
            .wait()
            .map_err(zerr("liveliness token"))?;
        let (prefix, root, host) = (prefix.to_string(), root.to_string(), part.host.clone());
        let work = move |stop: &AtomicBool| {
            let mut report = BridgeReport {
                host,
                ..BridgeReport::default()
            };
            report.error = links.carry(&prefix, &root, stop, &mut report).err();
            report
        };
        let thread = Background::spawn("vtt-bridge", work).map_err(|e| e.to_string())?;
        Ok(Bridge {
            part,
            session,
            peers,
            _token: token,
            _watch: watch,
            thread,
        })
    }

    /// Waits until every other host is up, `wait_s` at most; the host that never came.
    pub fn await_peers(&self, interrupted: &dyn Fn() -> bool) -> Result<(), String> {
        let deadline = Instant::now() + Duration::from_secs_f64(self.part.config.wait_s);
        loop {
            let missing: Vec<String> = {
                let p = self.peers.lock().expect("peers lock");
                self.part
                    .peers
                    .iter()
                    .filter(|h| !p.up.contains(*h))
                    .cloned()
                    .collect()
            };
            if missing.is_empty() {
                return Ok(());
            }
            if interrupted() {
                return Err("interrupted: the graph was stopped".into());
            }
            if Instant::now() >= deadline {
                return Err(format!(
                    "host {} never came: waited {} s (this host {} listens on {:?}, connects to {:?}){}",
                    missing.join(", "),
                    self.part.config.wait_s,
                    self.part.host,
                    self.part.config.listen,
                    self.part.config.connect,
                    match self.part.config.tls {
                        Some(_) => "; over TLS a host is refused unless its certificate is signed \
                                    by the other's ca and names the address it is reached at",
                        None => "",
                    }
                ));
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// The first other host that was lost or failed, said with the topics it carried; or the
    /// bridge's own failure.
    pub fn trouble(&self) -> Option<String> {
        if self.thread.ended() {
            return Some(format!(
                "host {}: the bridge to the other hosts stopped",
                self.part.host
            ));
        }
        self.peers.lock().expect("peers lock").trouble.clone()
    }

    /// True when every other host said it is done.
    pub fn peers_done(&self) -> bool {
        let p = self.peers.lock().expect("peers lock");
        self.part.peers.iter().all(|h| p.done.contains(h))
    }

    /// Tells the other hosts this host's part is done, or why it failed.
    pub fn say(&self, state: &str) {
        let key = format!("{}/status/{}", self.part.key, self.part.host);
        if let Err(e) = self.session.put(key, state.to_string()).wait() {
            eprintln!(
                "vtt: host {}: cannot tell the other hosts {state:?}: {e}",
                self.part.host
            );
        }
    }

    /// Stops carrying and closes the session; what was carried.
    pub fn finish(self) -> BridgeReport {
        let report = self.thread.finish().unwrap_or_else(|| BridgeReport {
            error: Some("the bridge thread panicked".into()),
            ..BridgeReport::default()
        });
        let _ = self.session.close().wait();
        report
    }
}

/// Follows the other hosts' tokens and states into `peers`.
fn watch_peers(
    session: &Session,
    part: &Part,
    peers: &Arc<Mutex<Peers>>,
) -> Result<(Subscriber<()>, Subscriber<()>), String> {
    let host_of_key = |key: &str| key.rsplit('/').next().unwrap_or_default().to_string();
    let (p, me) = (peers.clone(), part.clone());
    let tokens = (session.liveliness())
        .declare_subscriber(format!("{}/host/*", part.key))
        .history(true)
        .callback(move |s: Sample| {
            let host = host_of_key(s.key_expr().as_str());
            let mut p = p.lock().expect("peers lock");
            if s.kind() == SampleKind::Put {
                p.up.insert(host);
            } else if !p.done.contains(&host) && p.trouble.is_none() {
                let carried = me.carried_by(&host).join(", ");
                p.trouble = Some(format!("host {host} was lost (it carried: {carried})"));
            }
        })
        .wait()
        .map_err(zerr("liveliness subscriber"))?;
    let p = peers.clone();
    let states = (session.declare_subscriber(format!("{}/status/*", part.key)))
        .callback(move |s: Sample| {
            let host = host_of_key(s.key_expr().as_str());
            let text = String::from_utf8_lossy(&s.payload().to_bytes()).into_owned();
            let mut p = p.lock().expect("peers lock");
            if text == "done" {
                p.done.insert(host);
            } else if p.trouble.is_none() {
                p.trouble = Some(format!("host {host} failed: {text}"));
            }
        })
        .wait()
        .map_err(zerr("status subscriber"))?;
    Ok((tokens, states))
}

/// One topic sent to other hosts.
struct Outgoing {
    crossing: Crossing,
    publisher: Publisher<'static>,
    matched: bool,
}

/// One topic received from another host.
struct Incoming {
    crossing: Crossing,
    subscriber: Subscriber<FifoChannelHandler<Sample>>,
    readers: usize,
}

/// The Zenoh side of every crossing topic of this host.
struct Links {
    outgoing: Vec<Outgoing>,
    incoming: Vec<Incoming>,
}

/// Nanoseconds since the Unix epoch.
fn now_ns() -> u64 {
    (SystemTime::now().duration_since(UNIX_EPOCH)).map_or(0, |d| d.as_nanos() as u64)
}

/// A message's attachment: the topic's history and buffer, and when it was sent (ns since
/// the Unix epoch), three little-endian u64.
fn attachment(q: Qos) -> Vec<u8> {
    [q.history as u64, q.buffer as u64, now_ns()]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect()
}

/// The history and buffer, and the send time, of an attachment.
fn read_attachment(bytes: &[u8]) -> Option<(Qos, u64)> {
    let word = |i: usize| {
        Some(u64::from_le_bytes(
            bytes.get(i * 8..i * 8 + 8)?.try_into().ok()?,
        ))
    };
    let qos = Qos {
        history: word(0)? as usize,
        buffer: word(1)? as usize,
    };
    Some((qos, word(2)?))
}

impl Links {
    fn declare(session: &Session, part: &Part, cg: &CheckedGraph) -> Result<Links, String> {
        let key = |svc: &str| format!("{}/topic/{svc}", part.key);
        let mut outgoing = Vec::new();
        for c in &part.sends {
            let publisher = (session.declare_publisher(key(&c.service)))
                .congestion_control(zenoh::qos::CongestionControl::Block)
                .wait()
                .map_err(zerr("publisher"))?;
            outgoing.push(Outgoing {
                crossing: c.clone(),
                publisher,
                matched: false,
            });
        }
        let mut incoming = Vec::new();
        for c in &part.receives {
            let subscriber = (session.declare_subscriber(key(&c.service)))
                .with(FifoChannel::new(RECEIVE_QUEUE))
                .wait()
                .map_err(zerr("subscriber"))?;
            let readers = part.readers(cg, &c.service);
            incoming.push(Incoming {
                crossing: c.clone(),
                subscriber,
                readers,
            });
        }
        Ok(Links { outgoing, incoming })
    }

    /// Carries messages both ways until `stop`.
    fn carry(
        mut self,
        prefix: &str,
        root: &str,
        stop: &AtomicBool,
        report: &mut BridgeReport,
    ) -> Result<(), String> {
        let node = transport::create_supervisor_node(prefix, root, "vtt-bridge")
            .map_err(|e| e.to_string())?;
        let mut plugs: BTreeMap<String, Plug> = BTreeMap::new();
        let mut taps: Vec<Option<Tap>> = self.outgoing.iter().map(|_| None).collect();
        while !stop.load(Ordering::Acquire) {
            let mut moved = 0;
            for (o, tap) in self.outgoing.iter_mut().zip(&mut taps) {
                moved += o.send(&node, tap, report)?;
            }
            for i in &self.incoming {
                moved += i.receive(&node, &mut plugs, report)?;
            }
            if moved == 0 {
                std::thread::sleep(IDLE);
            }
        }
        Ok(())
    }
}

impl Outgoing {
    /// Sends what the tap holds, once the topic exists here and is read there.
    fn send(
        &mut self,
        node: &iceoryx2::prelude::Node<transport::Svc>,
        tap: &mut Option<Tap>,
        report: &mut BridgeReport,
    ) -> Result<usize, String> {
        let svc = &self.crossing.service;
        if tap.is_none() {
            *tap = Tap::open(node, svc, &self.crossing.message).map_err(|e| e.to_string())?;
        }
        if !self.matched {
            let status = self
                .publisher
                .matching_status()
                .wait()
                .map_err(zerr("matching"))?;
            self.matched = status.matching();
        }
        let (Some(tap), true) = (tap, self.matched) else {
            return Ok(0);
        };
        let qos = tap.qos();
        let mut failed = None;
        let mut bytes = 0;
        let drained = tap
            .drain(&mut |m| {
                bytes += m.len() as u64;
                let put = self
                    .publisher
                    .put(m.to_vec())
                    .attachment(attachment(qos))
                    .wait();
                if let Err(e) = put {
                    failed.get_or_insert(format!("zenoh: put {svc}: {e}"));
                }
            })
            .map_err(|e| e.to_string())?;
        if let Some(e) = failed {
            return Err(e);
        }
        *report.sent.entry(svc.clone()).or_default() += drained.messages as u64;
        report.bytes += bytes;
        Ok(drained.messages)
    }
}

impl Incoming {
    /// Writes what arrived into shared memory, opening the topic's plug on its first message.
    fn receive(
        &self,
        node: &iceoryx2::prelude::Node<transport::Svc>,
        plugs: &mut BTreeMap<String, Plug>,
        report: &mut BridgeReport,
    ) -> Result<usize, String> {
        let svc = &self.crossing.service;
        let mut n = 0;
        while let Some(sample) = self.subscriber.try_recv().map_err(zerr("receive"))? {
            let (qos, sent) = (sample.attachment())
                .and_then(|a| read_attachment(&a.to_bytes()))
                .ok_or_else(|| {
                    format!(
                        "{svc}: a message from host {} without its history and buffer",
                        self.crossing.from
                    )
                })?;
            if !plugs.contains_key(svc) {
                let plug = Plug::open(node, svc, &self.crossing.message, qos, self.readers)
                    .map_err(|e| e.to_string())?;
                plugs.insert(svc.clone(), plug);
            }
            let bytes = sample.payload().to_bytes();
            let latency = now_ns().saturating_sub(sent) as f64 * 1e-6;
            report
                .latency_ms
                .entry(svc.clone())
                .or_default()
                .push(latency);
            plugs[svc].send(&bytes).map_err(|e| format!("{svc}: {e}"))?;
            report.bytes += bytes.len() as u64;
            n += 1;
        }
        *report.received.entry(svc.clone()).or_default() += n as u64;
        Ok(n)
    }
}
