//! Writes a task's calibration design set (seed designs + builtin-operator variants) as
//! `*.xml` files: `cargo run --release --example design_set -- TASK N OUT_DIR` (no arguments:
//! two hopper variants into a temporary directory).

use std::sync::Arc;

use evolution::operators::OperatorContext;
use evolution::operators::builtin::BuiltinOperator;
use evolution::{EvolutionConfig, setup};

fn main() -> anyhow::Result<()> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    if args.is_empty() {
        // no arguments (as in CI): two hopper variants into a temporary directory
        let tmp = std::env::temp_dir().join(format!("morphogen-design-set-{}", std::process::id()));
        args = vec!["hopper".into(), "2".into(), tmp.display().to_string()];
    }
    let [task, n, out] = args.as_slice() else {
        anyhow::bail!("usage: design_set [TASK N OUT_DIR]");
    };
    let config = EvolutionConfig {
        task: task.parse()?,
        ..Default::default()
    };
    let parts = setup::components(&config, Arc::new(setup::rl_evaluator(&config)?))?;
    let seeds = morphogen::assets::seeds(&config, None)?;
    let bounds = setup::bounds(&config);
    let ctx = OperatorContext {
        task: &config.task,
        bounds: &bounds,
        generation: 1,
        island: 0,
        child: 0,
        history: &[],
    };
    let set = evolution::variants::design_set(
        &seeds,
        n.parse()?,
        &BuiltinOperator::default(),
        parts.validator.as_ref(),
        &ctx,
        0,
    )?;
    std::fs::create_dir_all(out)?;
    for d in &set {
        std::fs::write(format!("{out}/{}.xml", d.label), &d.xml)?;
        println!("{} {} {}", d.label, &d.hash[..16], d.edits.join(","));
    }
    Ok(())
}
