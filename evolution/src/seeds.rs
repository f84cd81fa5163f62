//! The designs a run starts from, and the paper's ablations of them: the task's seed designs
//! (default), the task's starting robot alone (`seed_designs: false`, `--no-seeds`: the
//! ablation without initial elite solutions, §5.4), and seed designs whose structure
//! parameters are randomly perturbed (`seed_perturbation`, `--seed-perturbation 0.1`: the
//! Appendix's "10 % random perturbation (rp)" of the initial genotypes).

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use crate::bounds::DesignBounds;
use crate::codec;
use crate::config::EvolutionConfig;
use crate::design::Design;
use crate::edits;
use crate::engine::SeedDesign;
use crate::error::{EvolutionError, Result};
use crate::rng::{Purpose, stream};

/// The designs a run starts from: `seeds` (the task's seed designs), or only the task's
/// starting robot ([`tasks::starting_robot_xml`]) when `config.seed_designs` is off; each
/// perturbed by `config.seed_perturbation` when that is above 0.
pub fn initial_designs(
    config: &EvolutionConfig,
    seeds: Vec<SeedDesign>,
) -> Result<Vec<SeedDesign>> {
    let designs = if config.seed_designs {
        seeds
    } else {
        let kind = config.task.kind().ok_or_else(|| {
            EvolutionError::Seeds(format!(
                "--no-seeds starts from a built-in task's starting robot; `{}` has none",
                config.task
            ))
        })?;
        vec![SeedDesign {
            name: format!("{}.xml (starting robot)", kind.name()),
            xml: tasks::starting_robot_xml(kind).to_string(),
        }]
    };
    if config.seed_perturbation <= 0.0 {
        return Ok(designs);
    }
    let bounds = crate::setup::bounds(config);
    designs
        .into_iter()
        .enumerate()
        .map(|(k, s)| {
            let mut rng = stream(config.seed, Purpose::SeedPerturbation, &[k as u64]);
            let xml = perturb(&s.xml, config.seed_perturbation, &bounds, &mut rng)
                .map_err(|e| EvolutionError::Seeds(format!("perturbing {}: {e}", s.name)))?;
            Ok(SeedDesign {
                name: format!(
                    "{} (perturbed ±{}%)",
                    s.name,
                    config.seed_perturbation * 100.0
                ),
                xml,
            })
        })
        .collect()
}

/// Scales the limb length and the radius of every body of `xml` by its own random factor in
/// [1 − `fraction`, 1 + `fraction`] (children at a limb's end move with it; values stay inside
/// `bounds`; a robot pushed into the floor is lifted). Returns the canonical XML.
pub fn perturb(
    xml: &str,
    fraction: f64,
    bounds: &DesignBounds,
    rng: &mut ChaCha8Rng,
) -> std::result::Result<String, String> {
    let model = codec::parse(xml)?;
    let mut d = Design::from_model(&model);
    let mut factor = || 1.0 + rng.random_range(-fraction..=fraction);
    for path in d.paths() {
        let (fl, fr) = (factor(), factor());
        edits::scale_length(&mut d, &path, fl, bounds);
        edits::scale_radius(&mut d, &path, fr, bounds);
    }
    crate::operators::builtin::finish(&d, &model, bounds).map(|(xml, _)| xml)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn root() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
    }

    fn limbs(xml: &str) -> Vec<(f64, f64)> {
        let d = Design::from_model(&codec::parse(xml).unwrap());
        d.paths()
            .iter()
            .filter_map(|p| {
                let n = d.node(p)?;
                let g = &n.geoms[crate::design::primary_geom(n)?];
                Some((crate::design::limb_length(g)?, g.size[0]))
            })
            .collect()
    }

    #[test]
    fn perturbation_scales_every_limb_within_the_fraction_deterministically() {
        let xml =
            std::fs::read_to_string(root().join("assets/seeds/hopper/gym_hopper.xml")).unwrap();
        let canonical = codec::write(&codec::parse(&xml).unwrap());
        let bounds = DesignBounds::for_task(&tasks::TaskKind::Hopper.into());
        let mut rng = stream(7, Purpose::SeedPerturbation, &[0]);
        let perturbed = perturb(&xml, 0.1, &bounds, &mut rng).unwrap();
        let mut again = stream(7, Purpose::SeedPerturbation, &[0]);
        assert_eq!(perturb(&xml, 0.1, &bounds, &mut again).unwrap(), perturbed);
        assert_ne!(perturbed, canonical);
        let (before, after) = (limbs(&canonical), limbs(&perturbed));
        assert_eq!(before.len(), after.len());
        assert!(before.len() >= 4);
        for ((l0, r0), (l1, r1)) in before.iter().zip(&after) {
            for (a, b) in [(l0, l1), (r0, r1)] {
                let ratio = b / a;
                assert!((0.9 - 1e-4..=1.1 + 1e-4).contains(&ratio), "{a} → {b}");
            }
        }
        assert!(
            before.iter().zip(&after).any(|(a, b)| a != b),
            "nothing moved"
        );
    }

    #[test]
    fn the_ablations_choose_and_perturb_the_initial_designs() {
        let mut config = EvolutionConfig::default();
        let hopper = crate::setup::load_seeds(&root().join("assets/seeds/hopper")).unwrap();
        let seeds = initial_designs(&config, hopper.clone()).unwrap();
        assert_eq!(seeds.len(), 5, "the hopper seed designs");
        config.seed_designs = false;
        let robot = initial_designs(&config, Vec::new()).unwrap();
        assert_eq!(robot.len(), 1);
        assert_eq!(robot[0].name, "hopper.xml (starting robot)");
        assert_eq!(
            robot[0].xml,
            std::fs::read_to_string(root().join("assets/robots/hopper.xml")).unwrap()
        );
        config.seed_designs = true;
        config.seed_perturbation = 0.1;
        let perturbed = initial_designs(&config, hopper).unwrap();
        assert_eq!(perturbed.len(), seeds.len());
        for (s, p) in seeds.iter().zip(&perturbed) {
            assert_eq!(p.name, format!("{} (perturbed ±10%)", s.name));
            assert_ne!(p.xml, codec::write(&codec::parse(&s.xml).unwrap()));
        }
        config.task = "nosuch".parse().unwrap();
        config.seed_designs = false;
        let err = initial_designs(&config, Vec::new())
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("nosuch") && err.contains("starting robot"),
            "{err}"
        );
    }
}
