//! The LLM flags `evolve` and `experiment` share (flattened into both with clap).

use std::path::PathBuf;

use evolution::config::LlmSettings;
use evolution::resume::Requested;

/// Where the llm operator's model is served and which prompts it gets.
#[derive(clap::Args)]
pub struct LlmArgs {
    /// OpenAI-compatible API base URL for the llm operator.
    #[arg(long)]
    pub llm_url: Option<String>,
    /// Model name for the llm operator.
    #[arg(long)]
    pub model: Option<String>,
    /// Prompt template directory for the llm operator.
    #[arg(long)]
    pub prompts: Option<PathBuf>,
}

impl LlmArgs {
    /// Overrides the configured settings with the flags given.
    pub fn apply(&self, llm: &mut LlmSettings) {
        if let Some(url) = &self.llm_url {
            llm.client.base_url = url.clone();
        }
        if let Some(model) = &self.model {
            llm.client.model = model.clone();
        }
        if self.prompts.is_some() {
            llm.prompts = self.prompts.clone();
        }
    }

    /// The settings these flags ask a `--resume` for.
    pub fn resume_requests(&self) -> Vec<Requested> {
        let mut r = Vec::new();
        if let Some(url) = &self.llm_url {
            r.push(Requested::new("--llm-url", "llm.client.base_url", url));
        }
        if let Some(model) = &self.model {
            r.push(Requested::new("--model", "llm.client.model", model));
        }
        if let Some(p) = &self.prompts {
            r.push(Requested::new("--prompts", "llm.prompts", p));
        }
        r
    }
}
