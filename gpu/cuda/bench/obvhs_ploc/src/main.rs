//! Times obvhs's PLOC builder (search distance 14, 64-bit Morton sort) on a .npy scene of float32
//! (N, 3, 3) triangles or (N, 2, 3) boxes, for reference/cli/programs/cpu_bench.py.
//!
//!     obvhs_ploc SCENE.npy REPEATS     prints one line per timed build: "ms <milliseconds>"
//!                                      (the first build, not among them, goes to stderr as "cold <ms>")
//!
//!     obvhs_ploc SCENE.npy memory      one build, then "rss_kib <resident before>" and "peak_kib <peak
//!                                      resident during it>" (Linux: the peak is reset first through
//!                                      /proc/self/clear_refs), for reference/cli/programs/native_memory.py
//!
//! Only `build_with_bvh` is timed: the boxes are made once before (our native build is timed
//! from boxes too), and the builder and tree are reused between builds as obvhs recommends.
use std::time::Instant;

use glam::Vec3A;
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::ploc::{PlocBuilder, PlocSearchDistance, SortPrecision};

fn read_npy(path: &str) -> (Vec<f32>, usize, usize) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    assert!(bytes.len() > 10 && &bytes[..6] == b"\x93NUMPY", "{path}: not a .npy file");
    let (header_len, start) = if bytes[6] == 1 {
        (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10)
    } else {
        (u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize, 12)
    };
    let header = std::str::from_utf8(&bytes[start..start + header_len]).expect("header");
    assert!(header.contains("'<f4'"), "{path}: expected float32 (<f4)");
    assert!(header.contains("'fortran_order': False"), "{path}: expected C order");
    let shape = &header[header.find('(').unwrap() + 1..header.find(')').unwrap()];
    let dims: Vec<usize> = shape.split(',').filter(|s| !s.trim().is_empty()).map(|s| s.trim().parse().unwrap()).collect();
    assert!(dims.len() == 3 && dims[2] == 3 && (dims[1] == 3 || dims[1] == 2), "{path}: shape {dims:?}");
    let data: Vec<f32> = bytes[start + header_len..]
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    assert_eq!(data.len(), dims[0] * dims[1] * 3, "{path}: truncated");
    (data, dims[0], dims[1])
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    assert!(args.len() == 3, "usage: obvhs_ploc SCENE.npy REPEATS|memory");
    let memory = args[2] == "memory";
    let repeats: usize = if memory { 0 } else { args[2].parse().expect("REPEATS") };
    let (data, n, corners) = read_npy(&args[1]);
    let aabbs: Vec<Aabb> = (0..n)
        .map(|i| {
            let p = |c: usize| Vec3A::new(data[(i * corners + c) * 3], data[(i * corners + c) * 3 + 1], data[(i * corners + c) * 3 + 2]);
            let (mut lo, mut hi) = (p(0), p(0));
            for c in 1..corners {
                lo = lo.min(p(c));
                hi = hi.max(p(c));
            }
            Aabb::new(lo, hi)
        })
        .collect();
    if memory {
        // The builder's and the tree's memory is what the build adds to the boxes already made.
        std::fs::write("/proc/self/clear_refs", "5").expect("resetting the peak resident size");
        let before = status_kib("VmRSS:");
        let mut builder = PlocBuilder::with_capacity(n);
        let mut bvh = Bvh2::default();
        let indices: Vec<u32> = (0..n as u32).collect();
        builder.build_with_bvh(&mut bvh, PlocSearchDistance::Medium, &aabbs, indices, SortPrecision::U64, 0);
        println!("rss_kib {before}");
        println!("peak_kib {}", status_kib("VmHWM:"));
        println!("nodes {}", bvh.nodes.len());
        return;
    }
    let mut builder = PlocBuilder::with_capacity(n);
    let mut bvh = Bvh2::default();
    for k in 0..repeats + 1 {
        let indices: Vec<u32> = (0..n as u32).collect();
        let start = Instant::now();
        builder.build_with_bvh(&mut bvh, PlocSearchDistance::Medium, &aabbs, indices, SortPrecision::U64, 0);
        let ms = start.elapsed().as_secs_f64() * 1e3;
        if k > 0 {
            println!("ms {ms:.4}"); // the first build warms the allocations up and is not reported
        } else {
            // The first build of a fresh process (thread pool and memory cold), for the cold
            // comparison of reference/cli/programs/native_profile.py; on stderr so stdout stays "ms" lines.
            eprintln!("cold {ms:.4}");
        }
    }
    eprintln!("obvhs 0.4 PLOC: {n} primitives, {} nodes, threads {}", bvh.nodes.len(), rayon_threads());
}

fn status_kib(field: &str) -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    let line = status.lines().find(|l| l.starts_with(field)).expect(field);
    line[field.len()..].trim().trim_end_matches("kB").trim().parse().expect(field)
}

fn rayon_threads() -> usize {
    std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
}
