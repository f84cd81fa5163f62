//! Assets compiled into the library and the `morphogen` binary, so an installed binary runs
//! from any directory: the seed designs of the four benchmark tasks (`assets/seeds/<task>/`).
//! A directory given with `--seeds DIR` (or `seeds_dir` in the configuration) replaces them.

use std::path::Path;

use evolution::{EvolutionConfig, EvolutionError, SeedDesign};
use tasks::TaskKind;

/// The built-in seed designs of `kind`, sorted by file name (as [`evolution::setup::load_seeds`]
/// orders a directory's).
pub fn builtin_seeds(kind: TaskKind) -> Vec<SeedDesign> {
    let table = match kind {
        TaskKind::Hopper => HOPPER,
        TaskKind::Ant => ANT,
        TaskKind::Swimmer => SWIMMER,
        TaskKind::Gap => GAP,
    };
    table
        .iter()
        .map(|(name, xml)| SeedDesign {
            name: (*name).to_string(),
            xml: (*xml).to_string(),
        })
        .collect()
}

/// The seed designs of a run: those in `dir` when given (every `*.xml`), else the built-in
/// ones of the configured task. A custom task without a directory is an error.
pub fn seeds(
    config: &EvolutionConfig,
    dir: Option<&Path>,
) -> Result<Vec<SeedDesign>, EvolutionError> {
    if let Some(dir) = dir.or(config.seeds_dir.as_deref()) {
        return evolution::setup::load_seeds(dir);
    }
    match config.task.kind() {
        Some(kind) => Ok(builtin_seeds(kind)),
        None => Err(EvolutionError::Seeds(format!(
            "task `{}` has no built-in seed designs; give a directory with --seeds DIR",
            config.task
        ))),
    }
}

const HOPPER: &[(&str, &str)] = &[
    (
        "gym_hopper.xml",
        include_str!("../assets/seeds/hopper/gym_hopper.xml"),
    ),
    (
        "half_cheetah.xml",
        include_str!("../assets/seeds/hopper/half_cheetah.xml"),
    ),
    (
        "nge_hopper.xml",
        include_str!("../assets/seeds/hopper/nge_hopper.xml"),
    ),
    (
        "stick_foot.xml",
        include_str!("../assets/seeds/hopper/stick_foot.xml"),
    ),
    (
        "walker2d.xml",
        include_str!("../assets/seeds/hopper/walker2d.xml"),
    ),
];

const ANT: &[(&str, &str)] = &[
    (
        "gym_ant.xml",
        include_str!("../assets/seeds/ant/gym_ant.xml"),
    ),
    (
        "hexapod.xml",
        include_str!("../assets/seeds/ant/hexapod.xml"),
    ),
    (
        "t2a_ant_two_segment.xml",
        include_str!("../assets/seeds/ant/t2a_ant_two_segment.xml"),
    ),
];

const SWIMMER: &[(&str, &str)] = &[
    (
        "swimmer3.xml",
        include_str!("../assets/seeds/swimmer/swimmer3.xml"),
    ),
    (
        "swimmer4.xml",
        include_str!("../assets/seeds/swimmer/swimmer4.xml"),
    ),
    (
        "swimmer5.xml",
        include_str!("../assets/seeds/swimmer/swimmer5.xml"),
    ),
];

const GAP: &[(&str, &str)] = &[
    (
        "gym_hopper_gap.xml",
        include_str!("../assets/seeds/gap/gym_hopper_gap.xml"),
    ),
    (
        "half_cheetah_gap.xml",
        include_str!("../assets/seeds/gap/half_cheetah_gap.xml"),
    ),
    (
        "stick_foot_gap.xml",
        include_str!("../assets/seeds/gap/stick_foot_gap.xml"),
    ),
    (
        "walker2d_gap.xml",
        include_str!("../assets/seeds/gap/walker2d_gap.xml"),
    ),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn built_in_seeds_are_the_asset_directories() {
        for kind in TaskKind::ALL {
            let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("assets/seeds")
                .join(kind.name());
            let on_disk = evolution::setup::load_seeds(&dir).unwrap();
            assert_eq!(
                builtin_seeds(kind),
                on_disk,
                "{kind}: add new seed files to the table"
            );
        }
    }
}
