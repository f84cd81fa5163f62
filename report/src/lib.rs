//! Results for MorphoGen runs (being implemented).
