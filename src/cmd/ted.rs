//! `morphogen ted`: tree edit distance between two robot files (kinematic and topology TED,
//! each with its normalised distance and similarity), or, with `--bracket`, unit-cost TED
//! between bracket-notation trees read from standard input (`tree1<TAB>tree2` per line, one
//! distance printed per line).

use std::io::{BufRead, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use ted::{KinematicCost, Normalized, RobotTree, UnitCost};

/// Arguments of `morphogen ted`.
#[derive(clap::Args)]
pub struct Args {
    /// The two robot files (MJCF) to compare.
    #[arg(value_name = "XML", num_args = 0..=2, required_unless_present = "bracket")]
    pub files: Vec<PathBuf>,
    /// Read `tree1<TAB>tree2` lines in bracket notation (`{a{b}{c}}`, labels compared as
    /// strings) from standard input and print one unit-cost distance per line.
    #[arg(long, conflicts_with_all = ["files", "json"])]
    pub bracket: bool,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs the subcommand.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    if args.bracket {
        let stdin = std::io::stdin();
        let stdout = std::io::stdout();
        bracket_lines(stdin.lock(), &mut std::io::BufWriter::new(stdout.lock()))?;
        return Ok(ExitCode::SUCCESS);
    }
    let [a, b] = args.files.as_slice() else {
        anyhow::bail!("give two robot files (or --bracket to read trees from standard input)");
    };
    let (ta, tb) = (load(a)?, load(b)?);
    let cost = KinematicCost::default();
    let d = ta.distance(&tb, &cost)?;
    if args.json {
        let out = serde_json::json!({
            "a": a.display().to_string(),
            "b": b.display().to_string(),
            "nodes": [ta.len(), tb.len()],
            "kinematic": d.kinematic,
            "topology": d.topology,
            "cost": cost,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!(
            "{} ({} bodies) vs {} ({} bodies)",
            a.display(),
            ta.len(),
            b.display(),
            tb.len()
        );
        print_line("kinematic", &d.kinematic);
        print_line("topology", &d.topology);
    }
    Ok(ExitCode::SUCCESS)
}

fn print_line(name: &str, n: &Normalized) {
    println!(
        "{name:<10} TED {:>10.4}   normalized {:.4}   similarity {:.4}",
        n.distance, n.normalized, n.similarity
    );
}

/// A robot file as its kinematic tree.
fn load(path: &PathBuf) -> anyhow::Result<RobotTree> {
    let model = mjcf::parse_file(path).with_context(|| format!("loading {}", path.display()))?;
    RobotTree::from_model(&model)
        .with_context(|| format!("{}: building its kinematic tree", path.display()))
}

/// The `--bracket` mode: one unit-cost distance per input line; the first bad line stops it
/// with an error naming the line.
fn bracket_lines(input: impl BufRead, out: &mut impl Write) -> anyhow::Result<()> {
    for (i, line) in input.lines().enumerate() {
        let n = i + 1;
        let line = line.with_context(|| format!("reading line {n}"))?;
        let line = line.strip_suffix('\r').unwrap_or(&line);
        let fields: Vec<&str> = line.split('\t').collect();
        let [t1, t2] = fields.as_slice() else {
            anyhow::bail!(
                "line {n}: expected two trees separated by one TAB, found {} field(s)",
                fields.len()
            );
        };
        let a = ted::parse_bracket(t1).with_context(|| format!("line {n}, first tree"))?;
        let b = ted::parse_bracket(t2).with_context(|| format!("line {n}, second tree"))?;
        let d = ted::distance(&a, &b, &UnitCost).with_context(|| format!("line {n}"))?;
        writeln!(out, "{d}")?;
    }
    out.flush()?;
    Ok(())
}
