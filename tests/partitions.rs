//! The spatial partitions traversed on the GPU (`raster::partitions`)
//! against brute force on the host (`ray::partition`): on random rays, a
//! third aimed at vertices and edges and some along the axes, over a mesh
//! with exact ties (coplanar squares drawn twice), every structure must
//! return brute force's first hit exactly (t bits and triangle index), and
//! its work counters must equal the host traversal's (it is the same
//! algorithm). Checked at the default loop budget, at a tiny one, where
//! every ray suspends and resumes many times, and with each structure's
//! index lists spread over three or four storage-buffer bindings and a
//! tree's nodes over two.

mod common;

use glam::DVec3;
use rand::{Rng, SeedableRng};
use trazo::raster::partitions::{PartitionCaster, KD_STACK, LIST_CHUNKS, NODE_CHUNKS};
use trazo::ray::partition::{Flat, FlatKind, Grid, KdTree, Split, Triangles, Work};
use trazo::ray::Ray;

const T_MAX: f64 = 1e30;

/// A bumpy closed sphere, duplicated coplanar squares (exact ties) and a
/// fan of thin triangles meeting at one vertex.
fn soup() -> Triangles {
    let mut v = Vec::new();
    let (nu, nv) = (16, 8);
    let at = |i: usize, j: usize| {
        let (u, w) = (
            std::f64::consts::TAU * i as f64 / nu as f64,
            std::f64::consts::PI * j as f64 / nv as f64,
        );
        let r = 1.0 + 0.1 * (3.0 * u).sin() * (2.0 * w).sin();
        DVec3::new(r * w.sin() * u.cos(), r * w.cos(), r * w.sin() * u.sin())
    };
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            v.push([a, b, c]);
            v.push([a, c, d]);
        }
    }
    for x in -3..3 {
        for y in -3..3 {
            let (x0, y0) = (x as f64 * 0.5, y as f64 * 0.5);
            let q = [
                DVec3::new(x0, y0, -1.5),
                DVec3::new(x0 + 0.5, y0, -1.5),
                DVec3::new(x0 + 0.5, y0 + 0.5, -1.5),
                DVec3::new(x0, y0 + 0.5, -1.5),
            ];
            for _ in 0..2 {
                v.push([q[0], q[1], q[2]]);
                v.push([q[0], q[2], q[3]]);
            }
        }
    }
    // A fan at (2, 0, 0): many triangles in one cell or leaf.
    let hub = DVec3::new(2.0, 0.0, 0.0);
    for k in 0..40 {
        let a = std::f64::consts::TAU * k as f64 / 40.0;
        let b = std::f64::consts::TAU * (k + 1) as f64 / 40.0;
        let p = |a: f64| hub + DVec3::new(0.0, 0.5 * a.cos(), 0.5 * a.sin());
        v.push([hub, p(a), p(b)]);
    }
    Triangles { v }
}

fn rays(tris: &Triangles, n: usize, seed: u64) -> Vec<Ray> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    (0..n)
        .map(|k| {
            let origin = DVec3::new(
                rng.random_range(-4.0..4.0),
                rng.random_range(-4.0..4.0),
                rng.random_range(-4.0..4.0),
            );
            let target = if k % 3 == 0 {
                let t = tris.v[rng.random_range(0..tris.v.len())];
                let s = rng.random_range(0.0..1.0);
                t[0] + (t[1] - t[0]) * if k % 2 == 0 { 0.0 } else { s }
            } else {
                DVec3::new(
                    rng.random_range(-1.5..2.5),
                    rng.random_range(-1.5..1.5),
                    rng.random_range(-1.6..1.5),
                )
            };
            let mut dir = target - origin;
            // Some rays run along an axis plane or an axis (zero components).
            match k % 17 {
                5 => dir.x = 0.0,
                11 => {
                    dir.y = 0.0;
                    dir.z = -0.0;
                }
                _ => {}
            }
            Ray { origin, dir }
        })
        .collect()
}

fn structures(tris: &Triangles) -> Vec<(&'static str, Option<Flat>)> {
    vec![
        ("brute", None),
        ("grid", Some(Grid::build(tris, 2.0).flatten())),
        ("octree", Some(KdTree::build(tris, Split::Octree).flatten())),
        ("kd-sah", Some(KdTree::build(tris, Split::Sah).flatten())),
        (
            "kd-median",
            Some(KdTree::build(tris, Split::Median).flatten()),
        ),
    ]
}

/// The host's first hit and work for `name`'s structure.
fn host(
    tris: &Triangles,
    name: &str,
    ray: &Ray,
    grid: &Grid,
    trees: &[KdTree; 3],
) -> (Option<(f64, u32)>, Work) {
    let mut w = Work::default();
    let hit = match name {
        "brute" => {
            w.tests = tris.v.len() as u64;
            tris.brute_force(ray, T_MAX)
        }
        "grid" => grid.first_hit(tris, ray, T_MAX, &mut w),
        "octree" => trees[0].first_hit(tris, ray, T_MAX, &mut w),
        "kd-sah" => trees[1].first_hit(tris, ray, T_MAX, &mut w),
        _ => trees[2].first_hit(tris, ray, T_MAX, &mut w),
    };
    (hit, w)
}

/// How a check loads its structures.
#[derive(Clone, Copy)]
enum Setup {
    Default,
    /// Loop steps a ray may run per pass.
    Budget(u32),
    /// Lists cut into three or four binding-sized chunks, a tree's nodes
    /// into two.
    Spread,
}

fn check(setup: Setup, n: usize, seed: u64) {
    let tris = soup();
    let rays = rays(&tris, n, seed);
    let grid = Grid::build(&tris, 2.0);
    let trees = [Split::Octree, Split::Sah, Split::Median].map(|s| KdTree::build(&tris, s));
    let expect: Vec<_> = rays.iter().map(|r| tris.brute_force(r, T_MAX)).collect();
    let hits = expect.iter().filter(|h| h.is_some()).count();
    assert!(hits > n / 2, "only {hits} of {n} rays hit");
    let mut g = common::gpu();
    let gpu = g.inner().gpu();
    let mut caster = PartitionCaster::new(gpu, &tris).unwrap();
    if let Setup::Budget(b) = setup {
        caster.set_budget(b);
    }
    for (name, flat) in structures(&tris) {
        if let (Setup::Spread, Some(f)) = (setup, &flat) {
            let per = f.items.len().div_ceil(LIST_CHUNKS).next_power_of_two();
            assert!(
                2 * per < f.items.len(),
                "{name}: lists in fewer than 3 chunks"
            );
            let per_node = match &f.kind {
                FlatKind::Tree { nodes, .. } => {
                    let n = nodes.len().div_ceil(NODE_CHUNKS).next_power_of_two();
                    assert!(n < nodes.len(), "{name}: nodes in one chunk");
                    n
                }
                FlatKind::Grid { .. } => 1,
            };
            caster.set_chunks(per as u32, per_node as u32);
        }
        caster.load(gpu, flat.as_ref()).unwrap();
        let cast = caster.cast(gpu, &rays, T_MAX).unwrap();
        assert_eq!(cast.hits.len(), n);
        if let Setup::Budget(_) = setup {
            assert!(cast.passes > 1, "{name}: no ray was suspended");
        }
        for (k, ray) in rays.iter().enumerate() {
            let got = cast.hits[k].map(|(t, i)| (t.to_bits(), i));
            let want = expect[k].map(|(t, i)| (t.to_bits(), i));
            assert_eq!(got, want, "{name}, ray {k}: {ray:?}");
            let (host_hit, host_work) = host(&tris, name, ray, &grid, &trees);
            assert_eq!(host_hit, expect[k], "host {name}, ray {k}");
            assert_eq!(cast.work[k], host_work, "{name} work, ray {k}");
        }
    }
    caster.destroy(gpu);
}

#[test]
fn every_structure_on_the_gpu_returns_brute_force_s_first_hit() {
    check(Setup::Default, 3000, 7);
}

#[test]
fn suspended_and_resumed_rays_return_the_same_hits_and_work() {
    check(Setup::Budget(100), 400, 8);
}

#[test]
fn structures_spread_over_several_bindings_return_the_same_hits_and_work() {
    check(Setup::Spread, 400, 9);
}

#[test]
fn lists_or_nodes_past_every_binding_are_refused() {
    let tris = soup();
    let flat = KdTree::build(&tris, Split::Sah).flatten();
    let FlatKind::Tree { nodes, .. } = &flat.kind else {
        panic!("a tree flattens to nodes");
    };
    let mut g = common::gpu();
    let gpu = g.inner().gpu();
    let mut caster = PartitionCaster::new(gpu, &tris).unwrap();
    let lists = (flat.items.len() / (LIST_CHUNKS + 1)) as u32;
    let records = (nodes.len() / (NODE_CHUNKS + 1)) as u32;
    for (list, node, what) in [
        (lists, u32::MAX, "partition lists"),
        (u32::MAX, records, "partition nodes"),
    ] {
        caster.set_chunks(list, node);
        let err = caster.load(gpu, Some(&flat)).unwrap_err().to_string();
        assert!(
            err.starts_with(what) && err.contains("storage-buffer bindings"),
            "{err}"
        );
    }
    caster.destroy(gpu);
}

#[test]
fn a_tree_deeper_than_the_stack_is_refused() {
    let tris = soup();
    let mut flat = KdTree::build(&tris, Split::Sah).flatten();
    if let FlatKind::Tree { depth, .. } = &mut flat.kind {
        *depth = KD_STACK;
    }
    let mut g = common::gpu();
    let gpu = g.inner().gpu();
    let mut caster = PartitionCaster::new(gpu, &tris).unwrap();
    let err = caster.load(gpu, Some(&flat)).unwrap_err().to_string();
    assert!(err.contains("stack"), "{err}");
    caster.destroy(gpu);
}
