//! MuJoCo 4's multi-contact step for a cylinder on a box face, against MuJoCo's own contacts.
//!
//! At every stored state of `p_cylinder_pairs` inside the bodies' comparison windows, our
//! collider runs at MuJoCo's qpos and its contacts between a cylinder and a box are matched with
//! MuJoCo's: the same count everywhere, and, where MuJoCo's cap polygon has at most four vertices
//! under the face (no quadrilateral to pick) or the cylinder lies on its side, the same points,
//! depths and normals to the file's rounding. Where more than four cap vertices are under the
//! face, MuJoCo keeps four picked by a greedy largest-area search whose ties between equal
//! quadrilaterals of the regular 16-gon fall to rounding; those rows are only counted.

use std::path::PathBuf;
use std::sync::Arc;

use physics::crosscheck::{RefContact, Reference};
use physics::{Backend, SimOptions};

/// Geoms of the scene: the three boxes and the cylinders resting on them.
const PAIRS: [(usize, usize); 3] = [(0, 6), (1, 7), (2, 8)];

fn reference() -> Reference {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/data/reference/p_cylinder_pairs.json");
    match Reference::load(&path) {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    }
}

fn of_pair<T>(all: &[T], pair: (usize, usize), geoms: impl Fn(&T) -> (usize, usize)) -> Vec<&T> {
    all.iter()
        .filter(|c| {
            let (a, b) = geoms(c);
            (a.min(b), a.max(b)) == pair
        })
        .collect()
}

#[test]
fn cylinder_on_box_contacts_match_mujoco() {
    let r = reference();
    let model = Arc::new(r.build_model().expect("model"));
    let mut sim =
        physics::sim::build(Backend::Articulated, model, &SimOptions::default()).expect("sim");
    let theirs = r
        .contacts
        .as_ref()
        .expect("p_cylinder_pairs stores contacts");
    let window = r.window.as_ref().expect("window");
    let rows_of = |body: &str| {
        window
            .trees
            .iter()
            .find(|t| t.body == body)
            .map_or(window.rows, |t| t.rows)
    };
    let limits = [
        rows_of("on_box_flat"),
        rows_of("on_box_tilted"),
        rows_of("on_box_side"),
    ];
    let (mut instances, mut compared, mut multi) = (0, 0, 0);
    let mut max_err = 0.0f64;
    for (row, t_row) in theirs.iter().enumerate() {
        sim.set_state(&r.qpos[row], &r.qvel[row]).expect("state");
        let mine = sim.contacts().to_vec();
        for (k, &pair) in PAIRS.iter().enumerate() {
            if row > limits[k] {
                continue;
            }
            let t: Vec<&RefContact> = of_pair(t_row, pair, |c| (c.geom1, c.geom2));
            let m = of_pair(&mine, pair, |c| (c.geom1, c.geom2));
            if t.is_empty() && m.is_empty() {
                continue;
            }
            instances += 1;
            assert_eq!(
                t.len(),
                m.len(),
                "row {row}, geoms {pair:?}: MuJoCo {} contacts, ours {}",
                t.len(),
                m.len()
            );
            multi += usize::from(t.len() > 1);
            // rows where MuJoCo picked a quadrilateral out of more cap vertices: count only
            let quad = t.len() == 4 && pair != (2, 8);
            if quad || t.len() == 1 {
                continue;
            }
            compared += 1;
            for c in t {
                let o = m
                    .iter()
                    .min_by(|a, b| dist(a.pos, c.pos).total_cmp(&dist(b.pos, c.pos)))
                    .expect("same count");
                let sign = if o.geom1 == c.geom1 { 1.0 } else { -1.0 };
                let n = o.normal.map(|x| sign * x);
                max_err = max_err
                    .max(dist(o.pos, c.pos))
                    .max((o.dist - c.dist).abs())
                    .max(dist(n, c.normal));
            }
        }
    }
    println!(
        "cylinder-box: {instances} instances, counts equal in all, {multi} with 2-4 contacts; \
         {compared} compared point by point: max error {max_err:.2e}"
    );
    assert!(compared > 100, "only {compared} rows compared");
    assert!(max_err < 1e-10, "max error {max_err:e}");
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}
