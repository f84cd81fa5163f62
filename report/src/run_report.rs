//! `morphogen report RUN`: plots, morphology pictures, a viewer page and `report.md` for a run,
//! written into the report's own directory (`RUN-report/` by default, never inside the run):
//!
//! ```text
//! OUT/report.md        the report (tables, links to everything below)
//! OUT/fitness.png      best (solid) and mean (dashed) proxy fitness per generation per island
//! OUT/diversity.png    mean pairwise structural distance per generation per island
//! OUT/training_fc.png  training curves of the final evaluation (when one exists, `RUN-final/`)
//! OUT/design_*.png     side and top views of the top designs and the best seed design
//! OUT/view.html        the interactive viewer (`morphogen view RUN`)
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use evolution::rundir::{beside, seed_name};
use evolution::{Individual, RunData};

use crate::diversity::{diversity_of, similarity_to_seeds};
use crate::error::{ReportError, Result, write_file};
use crate::finals::{FinalReport, read_finals};
use crate::markdown::{Table, percent_change, pm};
use crate::picture::{describe, draw_design};
use crate::plots::{Axes, diversity_series, fitness_series, line_plot, training_series};
use crate::scene::Scene;
use crate::viewer::{ViewerInput, ViewerOptions, write_viewer};

/// Settings of a report.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportOptions {
    /// Output directory (default: none = `RUN-report`, beside the run directory; it must not
    /// be inside the run directory).
    pub out: Option<PathBuf>,
    /// The run's final-evaluation directory (`morphogen final --out`) (default: none =
    /// `RUN-final` when it exists).
    pub finals: Option<PathBuf>,
    /// Top generated designs to draw and tabulate (default: 3).
    pub top: usize,
    /// Designs whose pairwise diversity is reported (default: 5, as in the paper's Table 4).
    pub diversity_top: usize,
    /// Also write the interactive viewer page (default: true).
    pub viewer: bool,
    /// Settings of that page.
    pub viewer_options: ViewerOptions,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            out: None,
            finals: None,
            top: 3,
            diversity_top: 5,
            viewer: true,
            viewer_options: ViewerOptions::default(),
        }
    }
}

/// What a report wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportSummary {
    /// The report directory.
    pub dir: PathBuf,
    /// `report.md`.
    pub markdown: PathBuf,
    /// Every file written, `report.md` last.
    pub files: Vec<PathBuf>,
}

fn f3(v: Option<f64>) -> String {
    v.map_or("–".into(), |x| format!("{x:.3}"))
}

/// The rows of the top-designs table.
fn designs_table(designs: &[(&str, &Individual)]) -> String {
    let mut t = Table::new(&[
        "design",
        "id",
        "gen",
        "island",
        "operator",
        "fitness (m)",
        "stage 1",
        "stage 2",
        "change",
    ]);
    for (name, d) in designs {
        t.row(vec![
            name.to_string(),
            d.id.to_string(),
            d.generation.to_string(),
            d.island.to_string(),
            format!("`{}`", d.origin),
            f3(d.fitness),
            f3(d.stage1),
            f3(d.stage2),
            d.change.clone().unwrap_or_default(),
        ]);
    }
    t.render()
}

/// Per operator edit: candidates, accepted, and how many beat their first parent.
fn edits_table(run: &RunData) -> String {
    let mut by: BTreeMap<String, (usize, usize, usize)> = BTreeMap::new();
    for ind in run
        .individuals
        .iter()
        .filter(|i| i.generation > 0 && !i.is_migrant_copy())
    {
        let e = by.entry(ind.origin.to_string()).or_default();
        e.0 += 1;
        if ind.accepted() {
            e.1 += 1;
            let parent = ind.parents.first().and_then(|&p| run.individual(p));
            if let (Some(f), Some(pf)) = (ind.fitness, parent.and_then(|p| p.fitness))
                && f > pf
            {
                e.2 += 1;
            }
        }
    }
    let mut t = Table::new(&[
        "operator:edit",
        "candidates",
        "accepted",
        "beat their parent",
    ]);
    for (op, (n, a, b)) in by {
        t.row(vec![
            format!("`{op}`"),
            n.to_string(),
            a.to_string(),
            b.to_string(),
        ]);
    }
    if t.is_empty() {
        return "No offspring yet.\n".into();
    }
    t.render()
}

/// Rejection reasons, grouped by their text up to the first colon.
fn rejections_table(run: &RunData) -> String {
    let mut by: BTreeMap<String, usize> = BTreeMap::new();
    for ind in &run.individuals {
        if let Some(r) = &ind.rejection_reason {
            let key: String = r.split(':').next().unwrap_or(r).chars().take(80).collect();
            *by.entry(key).or_default() += 1;
        }
    }
    if by.is_empty() {
        return "No candidate was rejected.\n".into();
    }
    let mut t = Table::new(&["reason", "candidates"]);
    let mut rows: Vec<(String, usize)> = by.into_iter().collect();
    rows.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    for (r, n) in rows {
        t.row(vec![r, n.to_string()]);
    }
    t.render()
}

fn final_section(
    fr: &FinalReport,
    final_dir: &Path,
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<String> {
    let mut s = format!(
        "### {} ({} steps, {} seeds, {} policy)\n\n{}\n",
        fr.controller,
        fr.steps,
        fr.config.seeds,
        fr.config.policy,
        fr.markdown_table()
    );
    if let (Some(top), Some(seed)) = (fr.top_design(), fr.best_seed()) {
        s.push_str(&format!(
            "Best design `{}` vs the best seed design `{}` (by distance): distance {} ({} vs {} m), return {}.\n\n",
            top.design.label,
            seed.design.label,
            percent_change(top.distance_mean, seed.distance_mean),
            pm(top.distance_mean, top.distance_std, 3),
            pm(seed.distance_mean, seed.distance_std, 3),
            percent_change(top.return_mean, seed.return_mean),
        ));
    }
    let curves: Vec<(String, Vec<PathBuf>)> = fr
        .designs
        .iter()
        .map(|d| {
            (
                d.design.label.clone(),
                d.runs
                    .iter()
                    .map(|r| FinalReport::seed_dir(final_dir, r).join("metrics.csv"))
                    .filter(|p| p.is_file())
                    .collect::<Vec<_>>(),
            )
        })
        .filter(|(_, f)| !f.is_empty())
        .collect();
    if !curves.is_empty() {
        let name = format!("training_{}.png", fr.controller.to_lowercase());
        let path = out.join(&name);
        line_plot(
            &path,
            &Axes {
                title: format!(
                    "{} training from scratch ({}): mean over seeds, range shaded",
                    fr.task, fr.controller
                ),
                x: "environment steps".into(),
                y: "training episode return".into(),
            },
            &training_series(&curves)?,
        )?;
        files.push(path);
        s.push_str(&format!("![training curves]({name})\n\n"));
    }
    Ok(s)
}

/// Where a tool that renders the run in `run` writes: `out`, or `default` beside the run.
/// A place inside the run directory is an error: a run directory is only written by its run.
pub fn output_outside_run(run: &Path, out: Option<&Path>, default: &str) -> Result<PathBuf> {
    let out = out.map_or_else(|| beside(run, default), Path::to_path_buf);
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    if abs(&out).starts_with(abs(run)) {
        return Err(ReportError::Config(format!(
            "{} is inside the run directory {}; reports never write into a run (the default \
             is {})",
            out.display(),
            run.display(),
            beside(run, default).display()
        )));
    }
    Ok(out)
}

/// The final-evaluation directory of the run in `run`: `given`, or `RUN-final` when it exists.
pub fn finals_dir(run: &Path, given: Option<&Path>) -> Option<PathBuf> {
    given.map(Path::to_path_buf).or_else(|| {
        let d = beside(run, "final");
        d.is_dir().then_some(d)
    })
}

/// Writes the report of the run in `run_dir`.
pub fn write_report(run_dir: &Path, opts: &ReportOptions) -> Result<ReportSummary> {
    let run = RunData::load(run_dir)?;
    let out = output_outside_run(run_dir, opts.out.as_deref(), "report")?;
    let final_dir = finals_dir(run_dir, opts.finals.as_deref());
    crate::error::create_dir(&out)?;
    let mut files = Vec::new();
    let mut md = summary_section(&run);
    md.push_str(&curves_section(&run, &out, &mut files)?);
    md.push_str(&designs_section(&run, opts.top, &out, &mut files)?);
    md.push_str(&finals_section(final_dir.as_deref(), &out, &mut files)?);
    md.push_str(&mujoco_section(run_dir)?);
    md.push_str(&diversity_section(&run, opts)?);
    md.push_str("## Operators\n\n");
    md.push_str(&edits_table(&run));
    md.push_str("\n### Rejections\n\n");
    md.push_str(&rejections_table(&run));
    md.push('\n');
    if opts.viewer {
        md.push_str(&viewer_section(run_dir, opts, final_dir, &out, &mut files)?);
    }
    let md_path = out.join("report.md");
    write_file(&md_path, md)?;
    files.push(md_path.clone());
    Ok(ReportSummary {
        dir: out,
        markdown: md_path,
        files,
    })
}

/// The title and the run's size and cost.
fn summary_section(run: &RunData) -> String {
    let mut md = format!(
        "# Run report: {} — {} operator, seed {}\n\n",
        run.config.task, run.config.operator, run.config.seed
    );
    let accepted = run.individuals.iter().filter(|i| i.accepted()).count();
    let progress = run.state.as_ref();
    let cpu: f64 = run.individuals.iter().map(|i| i.seconds).sum();
    md.push_str(&format!(
        "Run directory `{}`. {} islands × {} individuals, {} offspring per island per generation, \
         proxy fitness {}.\n\n\
         - generations completed: {}\n- candidates: {} ({} accepted, {} rejected)\n\
         - evaluations run: {}\n- evaluation time, summed over candidates: {:.0} s\n\n",
        run.dir.display(),
        run.config.islands,
        run.config.island_size,
        run.config.offspring,
        run.config.fitness.describe(),
        progress.map_or("–".into(), |p| p.generation.to_string()),
        run.individuals.len(),
        accepted,
        run.individuals.len() - accepted,
        progress.map_or("–".into(), |p| p.evaluations.to_string()),
        cpu
    ));
    md
}

/// Fitness and diversity over generations (two plots), if any generation ran.
fn curves_section(run: &RunData, out: &Path, files: &mut Vec<PathBuf>) -> Result<String> {
    if run.generations.is_empty() {
        return Ok(String::new());
    }
    let path = out.join("fitness.png");
    line_plot(
        &path,
        &Axes {
            title: format!(
                "{} · {} · proxy fitness per generation (solid best, dashed mean)",
                run.config.task, run.config.operator
            ),
            x: "generation".into(),
            y: "proxy fitness: distance (m)".into(),
        },
        &fitness_series(&run.generations),
    )?;
    files.push(path);
    let path = out.join("diversity.png");
    line_plot(
        &path,
        &Axes {
            title: format!(
                "{} · {} · island diversity (mean pairwise normalised kinematic TED)",
                run.config.task, run.config.operator
            ),
            x: "generation".into(),
            y: "diversity".into(),
        },
        &diversity_series(&run.generations),
    )?;
    files.push(path);
    Ok(
        "## Fitness and diversity\n\n![fitness](fitness.png)\n\n![diversity](diversity.png)\n\n"
            .into(),
    )
}

/// The `top` generated designs and the best seed design: a table and a picture each.
fn designs_section(
    run: &RunData,
    top: usize,
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<String> {
    let top = run.top_generated(top);
    let seeds = run.seed_designs();
    let best_seed = seeds
        .iter()
        .copied()
        .max_by(|a, b| evolution::individual::best_first(b, a));
    let mut named: Vec<(String, &Individual)> = top
        .iter()
        .enumerate()
        .map(|(i, d)| (format!("top {}", i + 1), *d))
        .collect();
    if let Some(s) = best_seed {
        named.push((format!("best seed ({})", seed_name(s)), s));
    }
    let mut md = String::from(
        "## Best designs\n\nRanked by proxy fitness, the score evolution itself used. \
         `morphogen final` retrains them from scratch over several seeds and may rank them \
         differently (an experiment's `results.md` ranks by that retrained distance).\n\n",
    );
    let rows: Vec<(&str, &Individual)> = named.iter().map(|(n, d)| (n.as_str(), *d)).collect();
    md.push_str(&designs_table(&rows));
    md.push('\n');
    for (i, (name, d)) in named.iter().enumerate() {
        let file = if i < top.len() {
            format!("design_top{}.png", i + 1)
        } else {
            "design_seed.png".to_string()
        };
        files.push(design_picture(name, d, &out.join(&file))?);
        md.push_str(&format!("![{name}]({file})\n\n"));
    }
    Ok(md)
}

/// Draws design `d` (called `name`) with its origin and proxy fitness into `path`.
fn design_picture(name: &str, d: &Individual, path: &Path) -> Result<PathBuf> {
    let model = mjcf::parse_str(&d.xml, ".", name).map_err(|e| ReportError::Design {
        design: format!("individual {}", d.id),
        message: e.to_string(),
    })?;
    draw_design(
        &Scene::from_model(&model),
        &format!(
            "{name}: individual {} (gen {}, {}) · proxy fitness {}",
            d.id,
            d.generation,
            d.origin,
            f3(d.fitness)
        ),
        &describe(&model),
        path,
    )?;
    Ok(path.to_path_buf())
}

/// The final evaluations in `final_dir`, or how to run them.
fn finals_section(
    final_dir: Option<&Path>,
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<String> {
    let mut md = String::from("## Final evaluation (retrained from scratch)\n\n");
    match final_dir {
        None => md.push_str(
            "Not run yet: `morphogen final RUN` retrains the top designs and the seed designs \
             over several seeds (into `RUN-final/`).\n\n",
        ),
        Some(dir) => {
            let finals = read_finals(dir)?;
            if finals.is_empty() {
                md.push_str(&format!("No final evaluation in `{}`.\n\n", dir.display()));
            }
            for fr in &finals {
                md.push_str(&final_section(fr, dir, out, files)?);
            }
        }
    }
    Ok(md)
}

/// Diversity of the top designs (paper Table 4) and novelty of the best (Table 3).
fn diversity_section(run: &RunData, opts: &ReportOptions) -> Result<String> {
    let mut md = String::from("## Diversity and novelty\n\n");
    let top_div: Vec<(String, String)> = run
        .top_generated(opts.diversity_top)
        .iter()
        .map(|d| (format!("id{}", d.id), d.xml.clone()))
        .collect();
    match diversity_of(&top_div)? {
        Some(d) => md.push_str(&format!(
            "Pairwise diversity of the top {} generated designs (paper Table 4): normalised \
             topology TED {:.3}, normalised kinematic TED {:.3}, limb-length JSD {:.3} bits.\n\n",
            d.designs, d.ted_topology, d.ted_kinematic, d.jsd
        )),
        None => md.push_str("Fewer than two generated designs: no pairwise diversity.\n\n"),
    }
    let seed_pairs: Vec<(String, String)> = run
        .seed_designs()
        .iter()
        .map(|s| (seed_name(s), s.xml.clone()))
        .collect();
    if let Some(best) = run.top_generated(opts.top).first()
        && let Some(sim) =
            similarity_to_seeds(&(format!("id{}", best.id), best.xml.clone()), &seed_pairs)?
    {
        md.push_str(&format!(
            "Similarity of the best design to its closest seed design `{}` (paper Table 3): \
             topology {:.1} %, kinematic {:.1} %.\n\n",
            sim.closest_seed,
            100.0 * sim.topology,
            100.0 * sim.kinematic
        ));
    }
    Ok(md)
}

/// The offline viewer page (`view.html`) and what it shows.
fn viewer_section(
    run_dir: &Path,
    opts: &ReportOptions,
    final_dir: Option<PathBuf>,
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<String> {
    let path = out.join("view.html");
    let viewer_options = ViewerOptions {
        finals: final_dir,
        ..opts.viewer_options.clone()
    };
    let page = write_viewer(
        &ViewerInput::Run(run_dir.to_path_buf()),
        &viewer_options,
        &path,
    )?;
    files.push(path);
    let mut md = format!(
        "## Viewer\n\n[view.html](view.html): the designs in 3-D, {}the lineage tree ({} nodes). \
         Opens offline in any browser.\n",
        if page.rollout {
            "a rollout of the best design, "
        } else {
            ""
        },
        page.lineage_nodes
    );
    for n in &page.notes {
        md.push_str(&format!("\n- {n}"));
    }
    md.push('\n');
    Ok(md)
}

/// "Best design in MuJoCo": the `evolve --verify-mujoco` check, if the run has one.
fn mujoco_section(run_dir: &Path) -> Result<String> {
    let path = run_dir.join(rl::mujoco::CHECK_FILE);
    let check = match rl::mujoco::MujocoCheck::read(run_dir) {
        Ok(Some(c)) => c,
        Ok(None) => return Ok(String::new()),
        Err(e) => return Err(ReportError::format(&path, e.to_string())),
    };
    let r = &check.replay;
    let mut s = format!(
        "## Best design in MuJoCo\n\nIndividual {} and its policy, {} episodes of mean \
         actions on our simulator and in MuJoCo 4.0.1 (same initial states; MuJoCo's reward \
         summed from MuJoCo's own state):\n\n",
        check.individual, r.episodes
    );
    s.push_str("| simulator | return | distance (m) | length |\n|---|---|---|---|\n");
    for (name, side) in [("ours", &r.ours), ("MuJoCo", &r.mujoco)] {
        s.push_str(&format!(
            "| {name} | {:.1} ± {:.1} | {:.3} ± {:.3} | {:.0} |\n",
            side.return_mean,
            side.return_std,
            side.distance_mean,
            side.distance_std,
            side.length_mean
        ));
    }
    s.push_str(&format!(
        "\nMuJoCo's return is {:.1} % of ours.\n\n",
        100.0 * r.return_ratio
    ));
    Ok(s)
}
