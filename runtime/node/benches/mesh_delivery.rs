//! Delivering a 1 M-triangle terrain mesh (500 000 vertices, 1 000 000 triangles: 28 MB) from
//! one node to another over iceoryx2: the copying send and receive against the loaned send
//! and the borrowed receive. `cargo bench -p vtt-node`.

#[path = "../tests/common/mod.rs"]
mod common;

use criterion::{criterion_group, criterion_main, Criterion};
use vtt_node::Qos;
use vtt_schemas::{TerrainMeshHeader, TerrainTriangle, TerrainVertex};

const VERTICES: usize = 500_000;
const TRIANGLES: usize = 1_000_000;

fn vertex(i: usize) -> TerrainVertex {
    TerrainVertex {
        p: [i as f64 * 0.25, (i % 707) as f64 * 0.25, 0.0],
    }
}

fn triangle(t: usize) -> TerrainTriangle {
    let v = (t / 2) as u32;
    TerrainTriangle {
        v: [v, v + 1, v + 2],
        class: 0,
    }
}

fn mesh_delivery(c: &mut Criterion) {
    let p = common::pair("bench", "mesh");
    let qos = Qos::LATEST;
    let tris_in = p
        .reader
        .slice_input::<TerrainTriangle, TerrainMeshHeader>("mesh", qos);
    let tris_out = p
        .writer
        .slice_output::<TerrainTriangle, TerrainMeshHeader>("mesh", qos);
    let (tris_in, tris_out) = (tris_in.unwrap(), tris_out.unwrap());
    let q = common::pair("bench-v", "mesh");
    let verts_in = q
        .reader
        .slice_input::<TerrainVertex, TerrainMeshHeader>("mesh", qos);
    let verts_out = q
        .writer
        .slice_output::<TerrainVertex, TerrainMeshHeader>("mesh", qos);
    let (verts_in, verts_out) = (verts_in.unwrap(), verts_out.unwrap());
    let header = TerrainMeshHeader::default();
    // The mesh as a node holds it, in its own memory.
    let verts: Vec<TerrainVertex> = (0..VERTICES).map(vertex).collect();
    let tris: Vec<TerrainTriangle> = (0..TRIANGLES).map(triangle).collect();
    let mut g = c.benchmark_group("deliver a 1M-triangle mesh");
    g.sample_size(20);
    g.bench_function("copy: send(&vec), try_recv() -> Vec", |b| {
        b.iter(|| {
            verts_out.send(&header, &verts).unwrap();
            tris_out.send(&header, &tris).unwrap();
            let v = verts_in.try_recv().unwrap().unwrap();
            let t = tris_in.try_recv().unwrap().unwrap();
            (v.1.len(), t.1.len())
        })
    });
    g.bench_function("loan: send_from_fn, try_borrow()", |b| {
        b.iter(|| {
            verts_out
                .send_from_fn(&header, VERTICES, |i| verts[i])
                .unwrap();
            tris_out
                .send_from_fn(&header, TRIANGLES, |t| tris[t])
                .unwrap();
            let v = verts_in.try_borrow().unwrap().unwrap();
            let t = tris_in.try_borrow().unwrap().unwrap();
            (v.items().len(), t.items().len())
        })
    });
    g.finish();
}

criterion_group!(benches, mesh_delivery);
criterion_main!(benches);
