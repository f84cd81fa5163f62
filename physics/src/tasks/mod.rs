//! The four locomotion tasks (being implemented).
