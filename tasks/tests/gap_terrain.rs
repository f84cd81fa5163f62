//! The gap task's box terrain is the same surface as T2A's PNG height field
//! (`tests/data/mjcf/t2a/local_mj3/gap.xml`, two copies of `gap_terrain.png`) loaded through
//! the MJCF loader, and the same as the boxes written in `assets/robots/gap.xml`.

use std::path::PathBuf;

use mjcf::GeomKind;
use tasks::{
    GapTerrain,
    terrain::{HFieldSurface, Terrain},
};

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(rel)
}

/// The height-field surface of T2A's gap.xml: the higher of the two copies.
fn t2a_surface() -> Vec<HFieldSurface> {
    let path = repo("tests/data/mjcf/t2a/local_mj3/gap.xml");
    let model = mjcf::parse_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let fields: Vec<HFieldSurface> = model
        .geoms
        .iter()
        .filter(|g| g.kind == GeomKind::HField)
        .map(|g| {
            let h = &model.hfields[g.hfield.expect("hfield geom names its field")];
            HFieldSurface {
                pos: g.pos,
                size: h.size,
                nrow: h.nrow,
                ncol: h.ncol,
                data: h.data.clone(),
            }
        })
        .collect();
    assert_eq!(fields.len(), 2, "T2A's gap.xml has two height-field geoms");
    fields
}

fn height(fields: &[HFieldSurface], x: f64, y: f64) -> Option<f64> {
    fields
        .iter()
        .filter_map(|f| f.height_at(x, y))
        .reduce(f64::max)
}

#[test]
fn boxes_match_the_png_height_field_away_from_edges_and_cross_it_at_the_edges() {
    let fields = t2a_surface();
    let gap = GapTerrain::default();
    let cell = 64.0 / 495.0;
    let edges: Vec<f64> = gap.platforms.iter().flatten().copied().collect();
    let mut compared = 0;
    let mut x = gap.x_range[0] + 1e-6;
    while x < gap.x_range[1] {
        let from_edge = edges
            .iter()
            .map(|e| (e - x).abs())
            .fold(f64::INFINITY, f64::min);
        for y in [-20.0, 0.0, 1.0, 31.0] {
            let h = height(&fields, x, y).expect("the height field covers the terrain");
            if from_edge > 2.0 * cell {
                assert!(
                    (h - gap.height_at(x)).abs() < 1e-6,
                    "x = {x}, y = {y}: height field {h}, boxes {}",
                    gap.height_at(x)
                );
                compared += 1;
            }
        }
        x += 0.005;
    }
    assert!(compared > 50_000, "{compared}");
    // Each box edge is where the piecewise-linear surface crosses half height (z = −0.5).
    let mid = (gap.platform_top + gap.floor_z) / 2.0;
    for p in &gap.platforms {
        for (edge, inside) in [(p[0], 1.0), (p[1], -1.0)] {
            if edge >= gap.x_range[1] {
                continue;
            }
            let just_in = height(&fields, edge + inside * 1e-3, 0.0).unwrap();
            let just_out = height(&fields, edge - inside * 1e-3, 0.0).unwrap();
            assert!(
                just_in > mid && just_out < mid,
                "edge {edge}: {just_out} .. {just_in}"
            );
        }
    }
    // 30 platforms with a low strip before the first one: 30 low stretches, as T2A's terrain.
    assert!(height(&fields, -14.5, 0.0).unwrap() < mid);
    assert_eq!(gap.platforms.len(), 30);
}

#[test]
fn the_gap_asset_writes_the_same_boxes() {
    let path = repo("assets/robots/gap.xml");
    let model = mjcf::parse_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let gap = GapTerrain::default();
    let written: Vec<_> = model.geoms.iter().filter(|g| g.body == 0).collect();
    let template = written[0].clone();
    let built = gap.geoms(&template);
    assert_eq!(written.len(), built.len());
    for (w, b) in written.iter().zip(&built) {
        assert_eq!((w.kind, &w.name), (b.kind, &b.name));
        for k in 0..3 {
            assert!(
                (w.pos[k] - b.pos[k]).abs() < 1e-9 && (w.size[k] - b.size[k]).abs() < 1e-9,
                "{}: {w:?} vs {b:?}",
                w.name
            );
        }
        assert_eq!(
            (w.condim, w.friction, w.solimp, w.margin),
            (b.condim, b.friction, b.solimp, b.margin)
        );
    }
    let terrain = Terrain::from_world(&model);
    let mut x = -15.5;
    while x < 81.5 {
        let a = terrain.height_at(x, 0.0);
        let b = gap.height_at(x);
        assert!(
            a == b || (a - b).abs() < 1e-9,
            "x = {x}: asset {a}, task {b}"
        );
        x += 0.0031;
    }
}
