//! Slices cross between processes' memory without the SDK copying them: a loaned send writes
//! in place, a borrowed receive reads in place (its items lie in a shared-memory mapping), and
//! the copying pair is counted as what it is. Real iceoryx2, no launcher.

mod common;

use vtt_node::Qos;
use vtt_schemas::{TerrainMeshHeader, TerrainTriangle};

/// True when `addr` lies in a mapping of a file under /dev/shm (`/proc/self/maps`).
fn in_shared_memory(addr: usize) -> bool {
    let maps = std::fs::read_to_string("/proc/self/maps").expect("/proc/self/maps");
    maps.lines().any(|l| {
        let mut f = l.split_whitespace();
        let range = f.next().unwrap_or_default();
        let path = f.nth(4).unwrap_or_default();
        let (lo, hi) = range.split_once('-').unwrap_or_default();
        let (lo, hi) = (
            usize::from_str_radix(lo, 16).unwrap_or(0),
            usize::from_str_radix(hi, 16).unwrap_or(0),
        );
        path.starts_with("/dev/shm/") && (lo..hi).contains(&addr)
    })
}

fn triangle(t: usize) -> TerrainTriangle {
    let v = t as u32;
    TerrainTriangle {
        v: [v, v + 1, v + 2],
        class: (t % 3) as u32,
    }
}

#[test]
fn a_million_triangles_travel_without_a_copy_in_the_sdk() {
    let n = 1_000_000;
    let p = common::pair("loan", "mesh");
    let input = p
        .reader
        .slice_input::<TerrainTriangle, TerrainMeshHeader>("mesh", Qos::LATEST);
    let output = p
        .writer
        .slice_output::<TerrainTriangle, TerrainMeshHeader>("mesh", Qos::LATEST);
    let (input, output) = (input.unwrap(), output.unwrap());
    let header = TerrainMeshHeader {
        triangle_count: n as u32,
        ..Default::default()
    };
    output.send_from_fn(&header, n, triangle).unwrap();
    let got = input.try_borrow().unwrap().expect("the sample arrived");
    assert_eq!(got.header().triangle_count, n as u32);
    assert_eq!(got.items().len(), n);
    assert!((0..n).step_by(9973).all(|t| got.items()[t] == triangle(t)));
    assert!(
        in_shared_memory(got.items().as_ptr() as usize),
        "read in place"
    );
    assert_eq!(
        p.writer.payload_bytes_copied() + p.reader.payload_bytes_copied(),
        0
    );
    drop(got);

    // The copying pair: one copy on each side, counted.
    let owned: Vec<TerrainTriangle> = (0..n).map(triangle).collect();
    output.send(&header, &owned).unwrap();
    let (_, copy) = input.try_recv().unwrap().expect("the sample arrived");
    assert_eq!(copy, owned);
    assert!(
        !in_shared_memory(copy.as_ptr() as usize),
        "a copy is on the heap"
    );
    let bytes = (n * std::mem::size_of::<TerrainTriangle>()) as u64;
    assert_eq!(p.writer.payload_bytes_copied(), bytes);
    assert_eq!(p.reader.payload_bytes_copied(), bytes);
}
