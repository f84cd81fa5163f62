//! `--prompts DIR`: a directory of replacement templates overrides the built-in ones by file
//! name; a misspelt file or field fails at load time, naming it.

mod common;

use std::sync::Arc;

use common::{PARENT_XML, temp_dir};
use llm::{LlmClient, LlmConfig, LlmOperator, MorphologyInfo, PromptError, PromptKind, PromptSet};

#[test]
fn a_prompts_dir_overrides_by_file_name_and_rejects_typos() {
    let dir = temp_dir("prompts-ok");
    std::fs::write(
        dir.join("mutation_user.txt"),
        "XML={current_xml} SCORE={current_fitness} TASK={task}",
    )
    .unwrap();
    std::fs::write(dir.join("notes.md"), "ignored: not a .txt").unwrap();
    let set = PromptSet::load_dir(&dir).unwrap();
    let builtin = PromptSet::builtin().unwrap();
    assert_eq!(
        set.get(PromptKind::CoderSystem),
        builtin.get(PromptKind::CoderSystem)
    );
    let client = LlmClient::with_key(LlmConfig::new("http://127.0.0.1:9/v1", "m"), None).unwrap();
    let op = LlmOperator::new(Arc::new(client), Arc::new(set), "ant");
    let parent = MorphologyInfo {
        xml: PARENT_XML.into(),
        fitness: Some(1.5),
        ..MorphologyInfo::default()
    };
    let msgs = op.mutation_messages(&parent, "").unwrap();
    assert_eq!(
        msgs[1].content,
        format!("XML=\n```xml\n{PARENT_XML}\n``` SCORE=1.50 TASK=ant")
    );

    let bad = temp_dir("prompts-typo-file");
    std::fs::write(bad.join("mutaton_user.txt"), "x").unwrap();
    let err = PromptSet::load_dir(&bad).unwrap_err();
    assert!(
        matches!(&err, PromptError::UnknownFile { path, expected } if path.ends_with("mutaton_user.txt") && expected.contains("mutation_user.txt")),
        "{err}"
    );

    let bad = temp_dir("prompts-typo-field");
    std::fs::write(
        bad.join("critic_user.txt"),
        "{current_xml}\n{rollout_stats}",
    )
    .unwrap();
    let err = PromptSet::load_dir(&bad).unwrap_err().to_string();
    assert!(
        err.contains("critic_user.txt")
            && err.contains("unknown field {rollout_stats}")
            && err.contains("{rollout_statistics}"),
        "{err}"
    );

    let missing = dir.join("does-not-exist");
    assert!(matches!(
        PromptSet::load_dir(&missing),
        Err(PromptError::Io { .. })
    ));
    for d in [dir, bad] {
        let _ = std::fs::remove_dir_all(d);
    }
}
