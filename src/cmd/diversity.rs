//! `morphogen diversity`: the pairwise structural (TED) and parameter (limb-length JSD)
//! diversity of a set of robot files, as in the paper's Appendix E: the tables and their
//! means over all pairs.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use ted::{Bins, KinematicCost, PairTable, RobotTree};

/// Arguments of `morphogen diversity`.
#[derive(clap::Args)]
pub struct Args {
    /// Robot files (MJCF), at least two.
    #[arg(value_name = "XML", num_args = 2.., required = true)]
    pub files: Vec<PathBuf>,
    /// Width of the limb-length bins, in metres.
    #[arg(long, default_value_t = Bins::default().width)]
    pub bin_width: f64,
    /// Number of limb-length bins (the last one is open-ended).
    #[arg(long, default_value_t = Bins::default().count)]
    pub bins: usize,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let robots: Vec<RobotTree> = args
        .files
        .iter()
        .map(|path| {
            let model =
                mjcf::parse_file(path).with_context(|| format!("loading {}", path.display()))?;
            RobotTree::from_model(&model)
                .with_context(|| format!("{}: building its kinematic tree", path.display()))
        })
        .collect::<anyhow::Result<_>>()?;
    let bins = Bins {
        width: args.bin_width,
        count: args.bins,
    };
    let report =
        ted::diversity(&robots, &KinematicCost::default(), &bins).map_err(|e| match e {
            // name the file rather than its position
            ted::DiversityError::NoLimbs { index } => {
                anyhow::anyhow!(
                    "{}: no capsule, cylinder, box or ellipsoid limb to take a length from",
                    args.files[index].display()
                )
            }
            other => other.into(),
        })?;
    let names: Vec<String> = args.files.iter().map(|p| p.display().to_string()).collect();
    if args.json {
        let out = serde_json::json!({ "files": names, "report": report });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(ExitCode::SUCCESS);
    }
    for (i, name) in names.iter().enumerate() {
        println!(
            "[{i}] {name} ({} bodies, {} limbs)",
            robots[i].len(),
            robots[i].limb_lengths().len()
        );
    }
    print_table(
        "topology TED, normalized (structural diversity)",
        &report.topology_normalized,
    );
    print_table("kinematic TED, normalized", &report.kinematic_normalized);
    print_table(
        &format!("limb-length JSD ({} bins of {} m)", bins.count, bins.width),
        &report.jsd,
    );
    println!();
    println!("pairs                            {}", report.pairs);
    println!(
        "mean topology TED (structural)   {:.4}",
        report.mean_topology()
    );
    println!(
        "mean kinematic TED               {:.4}",
        report.mean_kinematic()
    );
    println!("mean JSD (parameter)             {:.4}", report.mean_jsd());
    Ok(ExitCode::SUCCESS)
}

fn print_table(title: &str, table: &PairTable) {
    println!();
    println!("{title}");
    let n = table.values.len();
    print!("    ");
    for j in 0..n {
        print!("{:>8}", format!("[{j}]"));
    }
    println!();
    for (i, row) in table.values.iter().enumerate() {
        print!("{:<4}", format!("[{i}]"));
        for v in row {
            print!("{v:>8.4}");
        }
        println!();
    }
}
