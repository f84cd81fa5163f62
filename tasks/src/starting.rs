//! The four paper tasks' starting robots (`assets/robots/*.xml`, Transform2Act's), compiled into
//! the library so every tool can default to them without locating the repository.

use mjcf::{MjcfError, Model};

use crate::id::TaskKind;

/// Where the starting robot of `kind` lives in the repository.
pub fn starting_robot_path(kind: TaskKind) -> &'static str {
    match kind {
        TaskKind::Hopper => "assets/robots/hopper.xml",
        TaskKind::Ant => "assets/robots/ant.xml",
        TaskKind::Swimmer => "assets/robots/swimmer.xml",
        TaskKind::Gap => "assets/robots/gap.xml",
    }
}

/// The MJCF text of the starting robot of `kind` (self-contained: no includes, no files).
pub fn starting_robot_xml(kind: TaskKind) -> &'static str {
    match kind {
        TaskKind::Hopper => include_str!("../../assets/robots/hopper.xml"),
        TaskKind::Ant => include_str!("../../assets/robots/ant.xml"),
        TaskKind::Swimmer => include_str!("../../assets/robots/swimmer.xml"),
        TaskKind::Gap => include_str!("../../assets/robots/gap.xml"),
    }
}

/// The compiled starting robot of `kind`.
pub fn starting_robot(kind: TaskKind) -> Result<Model, MjcfError> {
    mjcf::parse_str(starting_robot_xml(kind), ".", starting_robot_path(kind))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn starting_robots_equal_the_asset_files() {
        for kind in TaskKind::ALL {
            let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../");
            let from_file =
                mjcf::parse_file(format!("{path}{}", starting_robot_path(kind))).unwrap();
            assert_eq!(starting_robot(kind).unwrap(), from_file, "{kind}");
        }
    }
}
