//! `morphogen view`: one self-contained HTML file (no network, no libraries: the 3-D drawing
//! is a hand-written projection on a `<canvas>`, see `viewer.js`) that shows designs in 3-D,
//! plays rollouts (the trajectory format of `morphogen rollout`) with play/pause and a time
//! slider, and a run's lineage tree coloured by fitness.
//!
//! Inputs: a run directory (its best designs, a rollout of the best one with its trained
//! policy, the lineage), one MJCF file (optionally rolled out with a policy), or a trajectory
//! JSON file.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use physics::Backend;
use serde_json::{Value, json};
use tasks::{TaskKind, Trajectory};

use crate::error::{ReportError, Result, read_to_string, write_file};
use crate::finals::{FinalReport, read_finals};
use crate::scene::{Scene, body_color};
use evolution::RunData;
use evolution::rundir::is_run_dir;

const TEMPLATE: &str = include_str!("template.html");
const CSS: &str = include_str!("viewer.css");
const JS: &str = include_str!("viewer.js");

/// What to show.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ViewerInput {
    /// A run directory.
    Run(PathBuf),
    /// One MJCF file.
    Xml(PathBuf),
    /// A trajectory JSON file (`morphogen rollout`).
    Trajectory(PathBuf),
}

impl ViewerInput {
    /// Tells the kind of input by looking at it: a run directory, `*.xml`, or a JSON file
    /// with the trajectory format tag.
    pub fn detect(path: &Path) -> Result<ViewerInput> {
        if path.is_dir() {
            if is_run_dir(path) {
                return Ok(ViewerInput::Run(path.to_path_buf()));
            }
            return Err(ReportError::BadRun(format!(
                "{} is a directory but not a run directory (no config.json and individuals.jsonl)",
                path.display()
            )));
        }
        if !path.is_file() {
            return Err(ReportError::BadRun(format!(
                "{} does not exist",
                path.display()
            )));
        }
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("xml") => Ok(ViewerInput::Xml(path.to_path_buf())),
            Some(e) if e.eq_ignore_ascii_case("json") => {
                Ok(ViewerInput::Trajectory(path.to_path_buf()))
            }
            _ => Err(ReportError::BadRun(format!(
                "{}: expected a run directory, an MJCF file (.xml) or a trajectory (.json)",
                path.display()
            ))),
        }
    }
}

/// Settings of a page.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewerOptions {
    /// Designs of a run to include, best first (default: 200).
    pub max_designs: usize,
    /// Poses of a rollout to include; longer rollouts are thinned evenly (default: 4000).
    pub max_poses: usize,
    /// Control steps of the rollout recorded for a run's best design (default: 400; 0: none).
    pub rollout_steps: usize,
    /// Seed of that rollout's reset noise (default: 0).
    pub rollout_seed: u64,
    /// Start playing rollouts when the page opens (default: true).
    pub autoplay: bool,
    /// For an MJCF file: the task to roll it out on with `policy` (default: none).
    pub task: Option<TaskKind>,
    /// For an MJCF file: the checkpoint directory to roll it out with (default: none).
    pub policy: Option<PathBuf>,
    /// Simulator backend of recorded rollouts (default: articulated).
    pub backend: Backend,
    /// For a run: its final-evaluation directory, whose policy trained from scratch is
    /// rolled out when there is one (default: none = `RUN-final` when it exists).
    pub finals: Option<PathBuf>,
}

impl Default for ViewerOptions {
    fn default() -> Self {
        ViewerOptions {
            max_designs: 200,
            max_poses: 4000,
            rollout_steps: 400,
            rollout_seed: 0,
            autoplay: true,
            task: None,
            policy: None,
            backend: Backend::Articulated,
            finals: None,
        }
    }
}

/// A written page, with what went into it.
#[derive(Debug, Clone, PartialEq)]
pub struct Page {
    /// The HTML.
    pub html: String,
    /// Scenes (designs and rollouts) on the page.
    pub scenes: usize,
    /// Whether a rollout is among them.
    pub rollout: bool,
    /// Nodes of the lineage tree (0 without a run).
    pub lineage_nodes: usize,
    /// Notes about what could not be included (e.g. no policy to roll out).
    pub notes: Vec<String>,
}

fn r4(x: f64) -> Value {
    if x.is_finite() {
        json!((x * 1e4).round() / 1e4)
    } else {
        Value::Null
    }
}

fn v3(v: &[f64]) -> Value {
    Value::Array(v.iter().map(|&x| r4(x)).collect())
}

/// The JSON the page's script reads for one scene.
fn scene_json(label: &str, info: &[(String, String)], scene: &Scene) -> Value {
    let geoms: Vec<Value> = scene
        .geoms
        .iter()
        .map(|g| {
            json!({
                "body": g.body, "type": g.kind, "size": v3(&g.size), "pos": v3(&g.pos),
                "quat": v3(&g.quat),
            })
        })
        .collect();
    let joints: Vec<Value> = scene
        .joints
        .iter()
        .map(|j| {
            json!({
                "body": j.body, "type": j.kind, "pos": v3(&j.pos), "axis": v3(&j.axis),
                "actuated": j.actuated, "name": j.name,
            })
        })
        .collect();
    let poses: Vec<Value> = scene
        .poses
        .iter()
        .map(|p| {
            let mut q = Vec::with_capacity(7 * p.pos.len());
            for (pos, quat) in p.pos.iter().zip(&p.quat) {
                q.extend(pos.iter().chain(quat.iter()).map(|&x| r4(x)));
            }
            json!({ "t": r4(p.t), "e": p.episode, "q": q })
        })
        .collect();
    // typical time between consecutive poses of one episode (for real-time playback)
    let mut dts: Vec<f64> = scene
        .poses
        .windows(2)
        .filter(|w| w[0].episode == w[1].episode)
        .map(|w| w[1].t - w[0].t)
        .filter(|d| *d > 0.0)
        .collect();
    dts.sort_by(f64::total_cmp);
    let pose_dt = dts.get(dts.len() / 2).copied().unwrap_or(0.0);
    json!({
        "label": label,
        "info": info.iter().map(|(k, v)| json!([k, v])).collect::<Vec<_>>(),
        "bodies": scene.bodies.iter().map(|b| json!({"name": b.name, "parent": b.parent})).collect::<Vec<_>>(),
        "geoms": geoms,
        "joints": joints,
        "poses": poses,
        "pose_dt": r4(pose_dt),
    })
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Fills the template. The JSON goes into a `<script type="application/json">` block, so
/// `</` is written `<\/` (the same string to a JSON parser) to keep it from ending the block.
fn render_page(title: &str, data: &Value) -> Result<String> {
    let json = serde_json::to_string(data)
        .map_err(|e| ReportError::Config(format!("serialising the page data: {e}")))?
        .replace("</", "<\\/");
    Ok(TEMPLATE
        .replace("{{TITLE}}", &html_escape(title))
        .replace("{{CSS}}", CSS)
        .replace("{{JS}}", JS)
        .replace("{{DATA}}", &json))
}

fn palette() -> Value {
    Value::Array((0..8).map(|i| v3(&body_color(i))).collect())
}

fn trajectory_scene(traj: &Trajectory, max_poses: usize, title: &str) -> Value {
    let scene = Scene::from_trajectory(traj, max_poses);
    let mut info = vec![
        ("task".to_string(), traj.task.to_string()),
        ("robot".to_string(), traj.robot.clone()),
        ("controller".to_string(), traj.controller.clone()),
        ("seed".to_string(), traj.seed.to_string()),
        (
            "control dt".to_string(),
            format!("{:.4} s", traj.control_dt),
        ),
    ];
    for (k, ep) in traj.episodes.iter().enumerate() {
        info.push((
            format!("episode {}", k + 1),
            format!(
                "return {:.1}, distance {:.3} m, {} steps{}",
                ep.episode_return,
                ep.distance,
                ep.length,
                if ep.terminated {
                    " (terminated)"
                } else if ep.unstable {
                    " (unstable)"
                } else {
                    ""
                }
            ),
        ));
    }
    scene_json(title, &info, &scene)
}

/// Reads a trajectory file, checking its format tag.
pub fn read_trajectory(path: &Path) -> Result<Trajectory> {
    let text = read_to_string(path)?;
    let v: Value =
        serde_json::from_str(&text).map_err(|e| ReportError::format(path, e.to_string()))?;
    let tag = v.get("format").and_then(Value::as_str);
    if tag != Some(tasks::trajectory::FORMAT) {
        return Err(ReportError::format(
            path,
            format!(
                "not a trajectory (format tag {:?}, expected \"{}\"; make one with `morphogen rollout`)",
                tag.unwrap_or("missing"),
                tasks::trajectory::FORMAT
            ),
        ));
    }
    serde_json::from_value(v).map_err(|e| ReportError::format(path, e.to_string()))
}

/// Builds the page for `input`.
pub fn build_page(input: &ViewerInput, opts: &ViewerOptions) -> Result<Page> {
    let mut notes = Vec::new();
    let (title, subtitle, scenes, lineage, rollout) = match input {
        ViewerInput::Trajectory(path) => {
            let traj = read_trajectory(path)?;
            let title = format!("{} rollout — {}", traj.task, traj.robot);
            let s = trajectory_scene(&traj, opts.max_poses, &title);
            (
                title,
                format!("{}", path.display()),
                vec![s],
                Value::Null,
                true,
            )
        }
        ViewerInput::Xml(path) => {
            let model = mjcf::parse_file(path).map_err(|e| ReportError::Design {
                design: path.display().to_string(),
                message: e.to_string(),
            })?;
            let label = path
                .file_name()
                .map_or("design".into(), |n| n.to_string_lossy().into_owned());
            let mut scenes = Vec::new();
            let mut rollout = false;
            if let (Some(task), Some(policy)) = (opts.task, &opts.policy) {
                let traj = crate::rollout::record_policy_rollout(
                    task,
                    Arc::new(model.clone()),
                    opts.backend,
                    policy,
                    opts.rollout_steps.max(1),
                    opts.rollout_seed,
                    &label,
                )?;
                scenes.push(trajectory_scene(
                    &traj,
                    opts.max_poses,
                    &format!("rollout of {label}"),
                ));
                rollout = true;
            }
            let info = vec![
                ("file".to_string(), path.display().to_string()),
                ("structure".to_string(), crate::picture::describe(&model)),
            ];
            scenes.push(scene_json(&label, &info, &Scene::from_model(&model)));
            (
                label.clone(),
                crate::picture::describe(&model),
                scenes,
                Value::Null,
                rollout,
            )
        }
        ViewerInput::Run(dir) => {
            let run = RunData::load(dir)?;
            run_page(&run, opts, &mut notes)?
        }
    };
    let lineage_nodes = lineage
        .get("nodes")
        .and_then(Value::as_array)
        .map_or(0, Vec::len);
    let n = scenes.len();
    let data = json!({
        "title": title,
        "subtitle": subtitle,
        "autoplay": opts.autoplay,
        "palette": palette(),
        "scenes": scenes,
        "lineage": lineage,
        "notes": notes,
    });
    Ok(Page {
        html: render_page(&title, &data)?,
        scenes: n,
        rollout,
        lineage_nodes,
        notes,
    })
}

type RunPage = (String, String, Vec<Value>, Value, bool);

fn individual_info(ind: &evolution::Individual) -> Vec<(String, String)> {
    let f = |v: Option<f64>| v.map_or("–".to_string(), |x| format!("{x:.3}"));
    let mut info = vec![
        ("id".to_string(), ind.id.to_string()),
        ("generation".to_string(), ind.generation.to_string()),
        ("island".to_string(), ind.island.to_string()),
        ("operator".to_string(), ind.origin.to_string()),
        (
            "parents".to_string(),
            ind.parents
                .iter()
                .map(|p| p.to_string())
                .collect::<Vec<_>>()
                .join(", "),
        ),
        ("fitness (m)".to_string(), f(ind.fitness)),
        ("stage 1".to_string(), f(ind.stage1)),
        ("stage 2".to_string(), f(ind.stage2)),
    ];
    if let Some(c) = &ind.change {
        info.push(("change".into(), c.clone()));
    }
    if let Some(g) = &ind.guidance {
        info.push(("guided by".into(), g.clone()));
    }
    if let Some(c) = &ind.critique {
        info.push(("critique".into(), c.text.clone()));
    }
    info.push((
        "hash".into(),
        ind.xml_hash.chars().take(12).collect::<String>(),
    ));
    info
}

/// The checkpoint to roll out the run's best design with: the best seed of the top design's
/// final evaluation (in `final_dir`) when there is one, else the policy stored with the
/// individual.
fn best_policy(run: &RunData, final_dir: Option<&Path>) -> Option<(PathBuf, String)> {
    let finals = final_dir
        .and_then(|d| read_finals(d).ok())
        .unwrap_or_default();
    if let Some(dir) = final_dir
        && let Some(top) = finals.first().and_then(FinalReport::top_design)
        && let Some(best) = top
            .runs
            .iter()
            .max_by(|a, b| a.distance_mean.total_cmp(&b.distance_mean))
    {
        let dir = rl::TrainDir::new(FinalReport::seed_dir(dir, best)).latest();
        if dir.is_dir() {
            return Some((
                dir,
                format!(
                    "policy trained from scratch in the final evaluation (seed {})",
                    best.seed
                ),
            ));
        }
    }
    let best = run.top_generated(1).into_iter().next()?;
    let rel = best.policy.as_ref()?;
    let dir = run.dir.join(rel);
    dir.exists()
        .then(|| (dir, "the run's fine-tuned (stage 2) policy".to_string()))
}

fn run_page(run: &RunData, opts: &ViewerOptions, notes: &mut Vec<String>) -> Result<RunPage> {
    let designs = run.top_any(opts.max_designs);
    if designs.is_empty() {
        return Err(ReportError::BadRun(format!(
            "{}: the run has no accepted design yet",
            run.dir.display()
        )));
    }
    let mut scenes = Vec::new();
    let mut rollout = false;
    // the rollout of the best generated design first, so the page opens playing it
    let top = run.top_generated(1).into_iter().next();
    let task = run.config.task.kind();
    if task.is_none() && opts.rollout_steps > 0 {
        notes.push(format!(
            "no rollout: the run's task `{}` is not a built-in task",
            run.config.task
        ));
    }
    let final_dir = crate::run_report::finals_dir(&run.dir, opts.finals.as_deref());
    if opts.rollout_steps > 0
        && let Some(best) = top
        && let Some(task) = task
    {
        match best_policy(run, final_dir.as_deref()) {
            Some((policy, what)) => {
                let model = mjcf::parse_str(&best.xml, ".", "best").map_err(|e| {
                    ReportError::Design {
                        design: format!("individual {}", best.id),
                        message: e.to_string(),
                    }
                })?;
                let label = format!("best design (id {})", best.id);
                match crate::rollout::record_policy_rollout(
                    task,
                    Arc::new(model),
                    run.config.backend,
                    &policy,
                    opts.rollout_steps,
                    opts.rollout_seed,
                    &label,
                ) {
                    Ok(traj) => {
                        let mut s = trajectory_scene(
                            &traj,
                            opts.max_poses,
                            &format!("rollout: best design, id {}", best.id),
                        );
                        if let Some(info) = s.get_mut("info").and_then(Value::as_array_mut) {
                            info.push(json!(["policy", what]));
                            info.push(json!(["policy dir", policy.display().to_string()]));
                        }
                        scenes.push(s);
                        rollout = true;
                    }
                    Err(e) => notes.push(format!("no rollout: {e}")),
                }
            }
            None => notes.push(format!(
                "no rollout: no policy of individual {} is left in the run directory (run `morphogen final` to train one)",
                best.id
            )),
        }
    }
    let mut scene_of: HashMap<&str, usize> = HashMap::new();
    for ind in &designs {
        let Ok(model) = mjcf::parse_str(&ind.xml, ".", "design") else {
            notes.push(format!("individual {} does not parse; left out", ind.id));
            continue;
        };
        let label = format!(
            "id {} · gen {} · {} · fitness {:.3}",
            ind.id,
            ind.generation,
            ind.origin,
            ind.fitness.unwrap_or(f64::NAN)
        );
        let mut info = individual_info(ind);
        info.push(("structure".into(), crate::picture::describe(&model)));
        scene_of.insert(ind.xml_hash.as_str(), scenes.len());
        scenes.push(scene_json(&label, &info, &Scene::from_model(&model)));
    }
    let accepted: Vec<&evolution::Individual> =
        run.individuals.iter().filter(|i| i.accepted()).collect();
    let ids: std::collections::HashSet<u64> = accepted.iter().map(|i| i.id).collect();
    let best_id = run.top_any(1).first().map(|b| b.id);
    let nodes: Vec<Value> = accepted
        .iter()
        .map(|i| {
            json!({
                "id": i.id, "gen": i.generation, "island": i.island,
                "fitness": i.fitness.map(r4),
                "op": i.origin.to_string(),
                "parents": i.parents.iter().filter(|p| ids.contains(p)).collect::<Vec<_>>(),
                "change": i.change,
                "scene": scene_of.get(i.xml_hash.as_str()),
            })
        })
        .collect();
    let lineage = json!({ "nodes": nodes, "best": best_id });
    let progress = run.state.as_ref();
    let title = format!(
        "{} run — {} operator, seed {}",
        run.config.task, run.config.operator, run.config.seed
    );
    let subtitle = format!(
        "{}: {} candidates ({} accepted), {} generations{}",
        run.dir.display(),
        run.individuals.len(),
        accepted.len(),
        progress.map_or(0, |p| p.generation),
        progress.map_or(String::new(), |p| format!(
            ", {} evaluations",
            p.evaluations
        ))
    );
    Ok((title, subtitle, scenes, lineage, rollout))
}

/// Builds the page for `input` and writes it to `out`.
pub fn write_viewer(input: &ViewerInput, opts: &ViewerOptions, out: &Path) -> Result<Page> {
    let page = build_page(input, opts)?;
    write_file(out, &page.html)?;
    Ok(page)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn data_cannot_close_the_script_block() {
        let html = render_page("a<b", &json!({"x": "</script><script>alert(1)"})).unwrap();
        assert!(!html.contains("</script><script>alert"));
        assert!(html.contains("<title>a&lt;b</title>"));
        let start = html.find("id=\"viewer-data\">").unwrap() + "id=\"viewer-data\">".len();
        let end = start + html[start..].find("</script>").unwrap();
        let v: Value = serde_json::from_str(&html[start..end]).unwrap();
        assert_eq!(v["x"], "</script><script>alert(1)");
    }

    #[test]
    fn page_has_no_external_resources() {
        let html = render_page("t", &json!({})).unwrap();
        for bad in ["http://", "https://", "src=\"", "<link", "@import"] {
            assert!(!html.contains(bad), "page references {bad}");
        }
    }
}
