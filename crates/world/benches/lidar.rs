//! One LiDAR scan of the default evaluation scene (50 × 50 m walls, 4 movers) at 360
//! and 1636 beams, and of a cluttered scene with static traps.

use criterion::{Criterion, criterion_group, criterion_main};
use omninav_kinematics::{Footprint, Pose};
use omninav_world::{Lidar, LidarConfig, MoverGen, ScenarioGenerator, StaticGen, World};
use std::hint::black_box;

fn default_scene() -> ScenarioGenerator {
    ScenarioGenerator {
        movers: MoverGen {
            count: 4,
            speed: omninav_world::Span(1.4, 1.4),
            ..Default::default()
        },
        ..Default::default()
    }
}

fn bench(c: &mut Criterion) {
    let scene = default_scene().generate(3).unwrap();
    let world = World::new(&scene).unwrap();
    let pose = Pose::new(1.0, -2.0, 0.3);
    for beams in [360, 1636] {
        let lidar = Lidar::new(LidarConfig {
            beams,
            ..Default::default()
        })
        .unwrap();
        let mut scan = lidar.new_scan();
        c.bench_function(&format!("scan_{beams}_beams_4_movers"), |b| {
            b.iter(|| world.scan(&lidar, black_box(&pose), &mut scan))
        });
    }
    let cluttered = ScenarioGenerator {
        statics: StaticGen {
            count: 8,
            ..Default::default()
        },
        ..default_scene()
    }
    .generate(5)
    .unwrap();
    let world = World::new(&cluttered).unwrap();
    let lidar = Lidar::new(LidarConfig::default()).unwrap();
    let mut scan = lidar.new_scan();
    c.bench_function("scan_360_beams_4_movers_8_static_traps", |b| {
        b.iter(|| world.scan(&lidar, black_box(&pose), &mut scan))
    });
    let fp = Footprint::default();
    c.bench_function("nearest_4_movers_8_static_traps", |b| {
        b.iter(|| world.nearest(&fp, black_box(&pose)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
