//! Criterion benchmark of the articulated backend: physics steps with random controls
//! (uniform in ctrlrange, resampled every 4 steps, seeded), single thread, on the gymnasium
//! hopper, ant and swimmer (the XML inside the MuJoCo reference files) and on generated
//! capsule chains of 4, 9, 15 and 30 bodies lying on the floor (free root, hinges alternating
//! yaw/pitch with ±60° limits, motors of gear 10; the "Chain n" of
//! `shared/research/rapier_scaling.md`), each with RK4 and with Euler.
//!
//! `ARTICULATED_BENCH_XML_OUT=DIR cargo bench -p morphogen-physics --bench articulated` also
//! writes every benchmarked XML to `DIR/<name>.xml`, so that MuJoCo can be timed on exactly the
//! same files (the side-by-side numbers in BENCHMARKS.md).

use std::hint::black_box;
use std::path::PathBuf;
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use physics::{Backend, SimOptions, Simulator};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// MJCF text of a chain of `n` capsules (r 0.04, 0.2 m long) lying along x on a plane.
pub fn chain_xml(n: usize, integrator: &str) -> String {
    let mut body = String::new();
    let mut close = String::new();
    for k in 0..n {
        let indent = "  ".repeat(k + 2);
        if k == 0 {
            body.push_str(&format!(
                "{indent}<body name=\"seg0\" pos=\"0 0 0.04\">\n{indent}  <freejoint name=\"root\"/>\n"
            ));
        } else {
            let axis = if k % 2 == 1 { "0 0 1" } else { "0 1 0" };
            body.push_str(&format!(
                "{indent}<body name=\"seg{k}\" pos=\"0.2 0 0\">\n{indent}  <joint name=\"j{k}\" type=\"hinge\" axis=\"{axis}\" range=\"-60 60\"/>\n"
            ));
        }
        body.push_str(&format!(
            "{indent}  <geom name=\"g{k}\" type=\"capsule\" fromto=\"0 0 0 0.2 0 0\" size=\"0.04\"/>\n"
        ));
        close = format!("{indent}</body>\n") + &close;
    }
    let motors: String = (1..n)
        .map(|k| format!("    <motor joint=\"j{k}\" gear=\"10\" ctrlrange=\"-1 1\"/>\n"))
        .collect();
    format!(
        r#"<mujoco model="chain{n}">
  <compiler angle="degree"/>
  <option timestep="0.005" integrator="{integrator}"/>
  <default>
    <joint damping="0.5" limited="true"/>
    <geom density="1000" contype="1" conaffinity="0" friction="1 0.005 0.0001"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="50 50 0.1" contype="0" conaffinity="1"/>
{body}{close}  </worldbody>
  <actuator>
{motors}  </actuator>
</mujoco>
"#
    )
}

fn reference_xml(name: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join(format!("../tests/data/reference/{name}.json"));
    let text = std::fs::read_to_string(&path).expect("reference file");
    let json: serde_json::Value = serde_json::from_str(&text).expect("reference JSON");
    json["xml"].as_str().expect("xml").to_string()
}

/// The benchmarked robots: (name, XML).
pub fn robots() -> Vec<(String, String)> {
    let mut out = vec![
        ("hopper".to_string(), reference_xml("c_hopper_zero")),
        ("ant".to_string(), reference_xml("f_ant_zero")),
        ("swimmer".to_string(), reference_xml("e_swimmer_wave")),
    ];
    for n in [4, 9, 15, 30] {
        for integ in ["RK4", "Euler"] {
            out.push((
                format!("chain{n}_{}", integ.to_lowercase()),
                chain_xml(n, integ),
            ));
        }
    }
    out
}

fn build(xml: &str, name: &str) -> Box<dyn Simulator> {
    let model = mjcf::parse_str(xml, ".", name).expect("bench XML parses");
    physics::build(
        Backend::Articulated,
        Arc::new(model),
        &SimOptions::default(),
    )
    .expect("builds")
}

/// Random controls: one row per 4 physics steps.
fn controls(sim: &dyn Simulator, rows: usize) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let acts = &sim.model().actuators;
    (0..rows)
        .map(|_| {
            acts.iter()
                .map(|a| {
                    let (lo, hi) = if a.ctrllimited {
                        (a.ctrlrange[0], a.ctrlrange[1])
                    } else {
                        (-1.0, 1.0)
                    };
                    lo + (hi - lo) * rng.random::<f64>()
                })
                .collect()
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let dump = std::env::var_os("ARTICULATED_BENCH_XML_OUT").map(PathBuf::from);
    let mut group = c.benchmark_group("articulated_100_steps");
    group.sample_size(20);
    for (name, xml) in robots() {
        if let Some(dir) = &dump {
            std::fs::create_dir_all(dir).expect("output directory");
            std::fs::write(dir.join(format!("{name}.xml")), &xml).expect("write XML");
        }
        let mut sim = build(&xml, &name);
        let ctrl = controls(sim.as_ref(), 250);
        let mut k = 0usize;
        group.bench_function(&name, |b| {
            b.iter(|| {
                for _ in 0..100 {
                    let u = &ctrl[(k / 4) % ctrl.len()];
                    if sim.step(u).is_err() {
                        sim.reset();
                    }
                    k += 1;
                }
                black_box(sim.qpos()[0])
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
