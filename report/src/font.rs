//! The font of every picture: the workspace's one embedded font ([`rl::font`]).

pub use rl::font::{FAMILY, draw_legend, register};
