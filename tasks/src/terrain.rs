//! The ground: T2A's gap terrain as boxes ([`GapTerrain`]), the world each task puts the robot
//! in ([`prepare_world`]), and surface-height queries over the world geoms ([`Terrain`]) used
//! for the ground reference and for lifting a robot clear of the ground at reset.

use mjcf::{Geom, GeomKind, Model, Vec3};

use crate::geometry::{geom_aabb, rotate};

/// T2A's platforms, derived from `gap_terrain.png` as MuJoCo compiles it in `gap.xml`: the
/// piecewise-linear height-field surface (two copies, at x = 17 and x = 49, the higher one wins
/// where they overlap) crosses half height (z = −0.5) at these x positions (m). 30 platforms;
/// the 29 gaps between them are 0.81–1.00 m wide; x < −14.17 is a low strip at the floor level.
/// `physics/tests/tasks_gap_terrain.rs` checks this table against the PNG height field.
const T2A_PLATFORMS: [[f64; 2]; 30] = [
    [-14.1679, -11.9467],
    [-10.9459, -8.7248],
    [-7.7378, -5.5018],
    [-4.5422, -2.2783],
    [-1.3339, 0.9388],
    [1.8849, 4.1442],
    [5.1090, 7.3403],
    [8.3310, 10.5518],
    [11.5532, 13.7740],
    [14.7679, 16.9964],
    [17.8321, 20.2212],
    [21.0541, 23.4409],
    [24.2622, 26.6472],
    [27.4578, 29.8428],
    [30.6661, 33.0523],
    [33.8849, 36.2740],
    [37.1090, 39.4948],
    [40.3310, 42.7200],
    [43.5532, 45.9408],
    [46.7679, 49.0005],
    [49.9646, 52.2212],
    [53.1674, 55.4409],
    [56.3842, 58.6472],
    [59.6074, 61.8428],
    [62.8313, 65.0523],
    [66.0530, 68.2740],
    [69.2712, 71.4948],
    [72.4717, 74.7200],
    [75.6703, 77.9408],
    [78.8848, 81.0000],
];

/// Platform terrain for the gap task: platform boxes from the floor level up to
/// `platform_top`, on a floor box whose top is at `floor_z`, spanning `x_range` (nothing beyond).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GapTerrain {
    /// Platforms as `[x_start, x_end]` (m), increasing and disjoint (default: T2A's 30
    /// platforms, see `docs/tasks.md`).
    pub platforms: Vec<[f64; 2]>,
    /// Height of the platform tops (m) (default: 0.5).
    pub platform_top: f64,
    /// Height of the gap floor (m) (default: −1.5).
    pub floor_z: f64,
    /// Extent of the terrain along x (m) (default: [−15, 81]).
    pub x_range: [f64; 2],
    /// Half-width of the terrain along y (m) (default: 2; T2A's height field is 32, but the
    /// gap task's robots are planar, their root stays at its y, and narrow boxes keep contact
    /// detection cheap: a 64 m wide box costs the articulated backend ~10× more per step).
    pub half_width_y: f64,
}

impl Default for GapTerrain {
    fn default() -> Self {
        GapTerrain {
            platforms: T2A_PLATFORMS.to_vec(),
            platform_top: 0.5,
            floor_z: -1.5,
            x_range: [-15.0, 81.0],
            half_width_y: 2.0,
        }
    }
}

impl GapTerrain {
    /// Checks the layout.
    pub fn validate(&self) -> Result<(), String> {
        let finite = self.platform_top.is_finite()
            && self.floor_z.is_finite()
            && self.half_width_y.is_finite()
            && self.x_range.iter().all(|v| v.is_finite());
        if !finite || self.platform_top <= self.floor_z || self.half_width_y <= 0.0 {
            return Err(
                "gap terrain needs finite sizes, platform_top > floor_z and half_width_y > 0"
                    .into(),
            );
        }
        if self.x_range[0] >= self.x_range[1] {
            return Err("gap terrain x_range must be increasing".into());
        }
        let mut last = self.x_range[0];
        for p in &self.platforms {
            if !(p[0].is_finite()
                && p[1].is_finite()
                && p[0] >= last
                && p[1] > p[0]
                && p[1] <= self.x_range[1])
            {
                return Err(format!(
                    "gap terrain platform {p:?} must lie in x_range, after the previous one, with start < end"
                ));
            }
            last = p[1];
        }
        Ok(())
    }

    /// The gaps between consecutive platforms, `[x_start, x_end]`.
    pub fn gaps(&self) -> Vec<[f64; 2]> {
        self.platforms
            .windows(2)
            .map(|w| [w[0][1], w[1][0]])
            .collect()
    }

    /// Terrain surface height at `x` (−∞ outside the terrain).
    pub fn height_at(&self, x: f64) -> f64 {
        if x < self.x_range[0] || x > self.x_range[1] {
            return f64::NEG_INFINITY;
        }
        if self.platforms.iter().any(|p| p[0] <= x && x <= p[1]) {
            self.platform_top
        } else {
            self.floor_z
        }
    }

    /// The low stretches (gap floors) as `[x_start, x_end]`: before the first platform, between
    /// platforms, after the last one.
    pub fn low_stretches(&self) -> Vec<[f64; 2]> {
        let mut out = Vec::with_capacity(self.platforms.len() + 1);
        let mut x = self.x_range[0];
        for p in &self.platforms {
            if p[0] > x {
                out.push([x, p[0]]);
            }
            x = p[1];
        }
        if self.x_range[1] > x {
            out.push([x, self.x_range[1]]);
        }
        out
    }

    /// The terrain as world geoms, with contact parameters copied from `template`: one box per
    /// platform (from the floor level up to `platform_top`) and one thin floor box (top at
    /// `floor_z`) per low stretch, in x order. Many small boxes rather than one long floor keep
    /// every geom's bounding sphere small, so collision detection can skip the far ones.
    pub fn geoms(&self, template: &Geom) -> Vec<Geom> {
        let floor_half_z = 0.05;
        let half_z = (self.platform_top - self.floor_z) / 2.0;
        let mut pieces: Vec<(f64, Geom)> = Vec::with_capacity(2 * self.platforms.len() + 1);
        for (i, p) in self.platforms.iter().enumerate() {
            let geom = world_box(
                template,
                &format!("platform{i}"),
                [(p[0] + p[1]) / 2.0, 0.0, self.floor_z + half_z],
                [(p[1] - p[0]) / 2.0, self.half_width_y, half_z],
            );
            pieces.push((p[0], geom));
        }
        for (i, l) in self.low_stretches().iter().enumerate() {
            let geom = world_box(
                template,
                &format!("gap_floor{i}"),
                [(l[0] + l[1]) / 2.0, 0.0, self.floor_z - floor_half_z],
                [(l[1] - l[0]) / 2.0, self.half_width_y, floor_half_z],
            );
            pieces.push((l[0], geom));
        }
        pieces.sort_by(|a, b| a.0.total_cmp(&b.0));
        pieces.into_iter().map(|(_, g)| g).collect()
    }
}

fn world_box(template: &Geom, name: &str, pos: Vec3, size: Vec3) -> Geom {
    Geom {
        name: name.to_string(),
        kind: GeomKind::Box,
        body: 0,
        size,
        pos,
        quat: mjcf::QUAT_IDENTITY,
        fromto: None,
        mass: 0.0,
        ..template.clone()
    }
}

/// Contact parameters of ground geoms the tasks add (T2A's floors: condim 3, MuJoCo's default
/// friction, solref and solimp).
pub fn default_ground(kind: GeomKind, name: &str, pos: Vec3, size: Vec3) -> Geom {
    Geom {
        name: name.to_string(),
        rgba: [0.8, 0.9, 0.8, 1.0],
        ..Geom::new(kind, 0, size, pos)
    }
}

/// The world a task puts the robot in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WorldKind {
    /// The robot file's own ground; a flat floor plane at z = 0 is added when the world body has
    /// no collidable geom.
    Floor,
    /// Every world geom of the file is replaced by the gap terrain (the task owns the world).
    Gap,
    /// No ground is needed (swimmer); the world is left as written.
    Fluid,
}

fn collides(g: &Geom) -> bool {
    g.contype != 0 || g.conaffinity != 0
}

/// Replaces the world body's geoms by `world` (robot geoms keep their order; every body's geom
/// list is re-indexed).
fn replace_world_geoms(model: &mut Model, world: Vec<Geom>) {
    let old = std::mem::take(&mut model.geoms);
    let mut remap = vec![usize::MAX; old.len()];
    let mut geoms = world;
    let n_world = geoms.len();
    for (i, g) in old.into_iter().enumerate() {
        if g.body != 0 {
            remap[i] = geoms.len();
            geoms.push(g);
        }
    }
    model.geoms = geoms;
    for (b, body) in model.bodies.iter_mut().enumerate() {
        body.geoms = if b == 0 {
            (0..n_world).collect()
        } else {
            body.geoms.iter().map(|&g| remap[g]).collect()
        };
    }
}

/// Puts the robot in the task's world: ground geoms and (if `physics` is given) the task's time
/// step, gravity and fluid.
pub fn prepare_world(
    model: &Model,
    world: WorldKind,
    gap: &GapTerrain,
    physics: Option<crate::options::WorldPhysics>,
) -> Model {
    let mut m = model.clone();
    if let Some(p) = physics {
        m.option.timestep = p.timestep;
        m.option.gravity = p.gravity;
        m.option.density = p.density;
        m.option.viscosity = p.viscosity;
        m.option.wind = [0.0; 3];
    }
    let world_geoms: Vec<&Geom> = m.geoms.iter().filter(|g| g.body == 0).collect();
    match world {
        WorldKind::Fluid => {}
        WorldKind::Floor => {
            if !world_geoms.iter().any(|g| collides(g)) {
                let mut geoms: Vec<Geom> = world_geoms.into_iter().cloned().collect();
                geoms.push(default_ground(
                    GeomKind::Plane,
                    "floor",
                    [0.0; 3],
                    [50.0, 50.0, 0.1],
                ));
                replace_world_geoms(&mut m, geoms);
            }
        }
        WorldKind::Gap => {
            let template = world_geoms
                .iter()
                .find(|g| collides(g))
                .map(|g| (*g).clone())
                .unwrap_or_else(|| default_ground(GeomKind::Box, "", [0.0; 3], [1.0; 3]));
            let template = Geom {
                hfield: None,
                material: None,
                ..template
            };
            replace_world_geoms(&mut m, gap.geoms(&template));
        }
    }
    m
}

/// One piece of ground for height queries.
#[derive(Debug, Clone, PartialEq)]
enum Piece {
    /// A horizontal plane (infinite) at this height.
    Plane(f64),
    /// A solid given by its world bounding box.
    Solid { lo: Vec3, hi: Vec3 },
    /// A height field (not rotated).
    HField(HFieldSurface),
}

/// A height field placed in the world: `z = pos.z + elevation · data` on a grid of
/// `ncol × nrow` samples spanning `pos.x ± rx`, `pos.y ± ry`.
#[derive(Debug, Clone, PartialEq)]
pub struct HFieldSurface {
    /// Geom position (m).
    pub pos: Vec3,
    /// `[rx, ry, elevation, base]` (m).
    pub size: [f64; 4],
    /// Rows (along y).
    pub nrow: usize,
    /// Columns (along x).
    pub ncol: usize,
    /// Row-major samples in [0, 1], row 0 at y = −ry.
    pub data: Vec<f32>,
}

impl HFieldSurface {
    fn sample(&self, r: usize, c: usize) -> f64 {
        self.pos[2] + self.size[2] * f64::from(self.data[r * self.ncol + c])
    }

    /// Grid coordinates of a world point (column, row), or None outside.
    fn grid(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        let u = (x - self.pos[0] + self.size[0]) / (2.0 * self.size[0]) * (self.ncol - 1) as f64;
        let v = (y - self.pos[1] + self.size[1]) / (2.0 * self.size[1]) * (self.nrow - 1) as f64;
        let inside = |t: f64, n: usize| (-1e-9..=(n - 1) as f64 + 1e-9).contains(&t);
        (inside(u, self.ncol) && inside(v, self.nrow)).then_some((u, v))
    }

    /// Surface height at `(x, y)`, linear on the two triangles of each grid cell (split along
    /// the diagonal from sample (c, r) to (c + 1, r + 1)); None outside the field.
    pub fn height_at(&self, x: f64, y: f64) -> Option<f64> {
        if self.ncol < 2 || self.nrow < 2 {
            return None;
        }
        let (u, v) = self.grid(x, y)?;
        let c = (u.floor().max(0.0) as usize).min(self.ncol - 2);
        let r = (v.floor().max(0.0) as usize).min(self.nrow - 2);
        let (s, t) = (u - c as f64, v - r as f64);
        let h00 = self.sample(r, c);
        let h11 = self.sample(r + 1, c + 1);
        Some(if s >= t {
            let h10 = self.sample(r, c + 1);
            h00 + s * (h10 - h00) + t * (h11 - h10)
        } else {
            let h01 = self.sample(r + 1, c);
            h00 + t * (h01 - h00) + s * (h11 - h01)
        })
    }

    /// Highest sample in the grid cells touching the rectangle, or None if it misses the field.
    fn max_in(&self, lo: [f64; 2], hi: [f64; 2]) -> Option<f64> {
        if self.ncol < 2 || self.nrow < 2 {
            return None;
        }
        let to_u = |x: f64| {
            (x - self.pos[0] + self.size[0]) / (2.0 * self.size[0]) * (self.ncol - 1) as f64
        };
        let to_v = |y: f64| {
            (y - self.pos[1] + self.size[1]) / (2.0 * self.size[1]) * (self.nrow - 1) as f64
        };
        let (u0, u1, v0, v1) = (to_u(lo[0]), to_u(hi[0]), to_v(lo[1]), to_v(hi[1]));
        let (nc, nr) = ((self.ncol - 1) as f64, (self.nrow - 1) as f64);
        if u1 < 0.0 || u0 > nc || v1 < 0.0 || v0 > nr {
            return None;
        }
        let (c0, c1) = (u0.floor().max(0.0) as usize, (u1.ceil().min(nc)) as usize);
        let (r0, r1) = (v0.floor().max(0.0) as usize, (v1.ceil().min(nr)) as usize);
        let mut best = f64::NEG_INFINITY;
        for r in r0..=r1 {
            for c in c0..=c1 {
                best = best.max(self.sample(r, c));
            }
        }
        Some(best)
    }
}

/// The ground of a world, for height queries: horizontal planes (infinite), height fields (not
/// rotated) and every other collidable world geom as its bounding box. Tilted planes and rotated
/// height fields are ignored.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Terrain {
    pieces: Vec<Piece>,
}

impl Terrain {
    /// The collidable world geoms of `model`.
    pub fn from_world(model: &Model) -> Terrain {
        let mut pieces = Vec::new();
        for g in model.geoms.iter().filter(|g| g.body == 0 && collides(g)) {
            let upright = {
                let n = rotate(g.quat, [0.0, 0.0, 1.0]);
                n[2] > 1.0 - 1e-9
            };
            match g.kind {
                GeomKind::Plane => {
                    if upright {
                        pieces.push(Piece::Plane(g.pos[2]));
                    }
                }
                GeomKind::HField => {
                    let aligned = g.quat == mjcf::QUAT_IDENTITY;
                    if let (true, Some(h)) = (aligned, g.hfield.and_then(|i| model.hfields.get(i)))
                    {
                        pieces.push(Piece::HField(HFieldSurface {
                            pos: g.pos,
                            size: h.size,
                            nrow: h.nrow,
                            ncol: h.ncol,
                            data: h.data.clone(),
                        }));
                    }
                }
                _ => {
                    let (lo, hi) = geom_aabb(g, [0.0; 3], mjcf::QUAT_IDENTITY);
                    pieces.push(Piece::Solid { lo, hi });
                }
            }
        }
        Terrain { pieces }
    }

    /// Whether there is any ground at all.
    pub fn is_empty(&self) -> bool {
        self.pieces.is_empty()
    }

    /// Highest ground surface at `(x, y)` (−∞ where there is none).
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        self.pieces
            .iter()
            .filter_map(|p| match p {
                Piece::Plane(z) => Some(*z),
                Piece::Solid { lo, hi } => {
                    (lo[0] <= x && x <= hi[0] && lo[1] <= y && y <= hi[1]).then_some(hi[2])
                }
                Piece::HField(h) => h.height_at(x, y),
            })
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Highest ground surface anywhere over the rectangle `lo..hi` in x–y (−∞ where there is
    /// none); conservative for height fields (whole grid cells).
    pub fn max_height_over(&self, lo: [f64; 2], hi: [f64; 2]) -> f64 {
        self.pieces
            .iter()
            .filter_map(|p| match p {
                Piece::Plane(z) => Some(*z),
                Piece::Solid { lo: a, hi: b } => {
                    (a[0] <= hi[0] && lo[0] <= b[0] && a[1] <= hi[1] && lo[1] <= b[1])
                        .then_some(b[2])
                }
                Piece::HField(h) => h.max_in(lo, hi),
            })
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t2a_layout_has_30_platforms_and_29_gaps_of_about_a_metre() {
        let t = GapTerrain::default();
        t.validate().unwrap();
        assert_eq!(t.platforms.len(), 30);
        let gaps = t.gaps();
        assert_eq!(gaps.len(), 29);
        for g in &gaps {
            let w = g[1] - g[0];
            assert!((0.8..=1.01).contains(&w), "gap {g:?} is {w} m wide");
        }
        // Centre spacing ≈ 3.2 m.
        for w in gaps.windows(2) {
            let d = (w[1][0] + w[1][1]) / 2.0 - (w[0][0] + w[0][1]) / 2.0;
            assert!((3.1..3.3).contains(&d), "spacing {d}");
        }
        // The start (x = 0) is on a platform, the first gap begins at 0.94.
        assert_eq!(t.height_at(0.0), 0.5);
        assert_eq!(t.height_at(1.2), -1.5);
        assert_eq!(t.height_at(81.5), f64::NEG_INFINITY);
    }

    #[test]
    fn terrain_boxes_give_the_same_heights_as_the_layout() {
        let gap = GapTerrain::default();
        let template = default_ground(GeomKind::Box, "", [0.0; 3], [1.0; 3]);
        let mut model_geoms = gap.geoms(&template);
        for g in &mut model_geoms {
            g.body = 0;
        }
        let pieces = model_geoms
            .iter()
            .map(|g| {
                let (lo, hi) = geom_aabb(g, [0.0; 3], mjcf::QUAT_IDENTITY);
                Piece::Solid { lo, hi }
            })
            .collect();
        let terrain = Terrain { pieces };
        let mut x = -16.0;
        while x < 82.0 {
            let a = terrain.height_at(x, 0.3);
            let b = gap.height_at(x);
            assert!(
                a == b || (a - b).abs() < 1e-12,
                "x = {x}: boxes {a}, layout {b}"
            );
            x += 0.0137;
        }
    }

    #[test]
    fn bad_layouts_are_rejected() {
        let mut t = GapTerrain::default();
        t.platforms.swap(0, 1);
        assert!(t.validate().is_err());
        let t = GapTerrain {
            platform_top: -2.0,
            ..GapTerrain::default()
        };
        assert!(t.validate().is_err());
    }

    #[test]
    fn hfield_interpolates_linearly_between_samples() {
        let h = HFieldSurface {
            pos: [0.0, 0.0, -1.0],
            size: [1.0, 1.0, 2.0, 0.1],
            nrow: 2,
            ncol: 3,
            data: vec![0.0, 1.0, 0.5, 0.0, 1.0, 0.5],
        };
        assert!((h.height_at(-1.0, 0.0).unwrap() - (-1.0)).abs() < 1e-12);
        assert!((h.height_at(-0.5, 0.2).unwrap() - 0.0).abs() < 1e-12);
        assert!((h.height_at(0.0, -0.9).unwrap() - 1.0).abs() < 1e-12);
        assert!((h.height_at(0.5, 0.9).unwrap() - 0.5).abs() < 1e-12);
        assert!(h.height_at(1.5, 0.0).is_none());
        assert_eq!(h.max_in([-1.0, -1.0], [-0.9, 1.0]), Some(1.0));
    }
}
