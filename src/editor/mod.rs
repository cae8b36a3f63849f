//! The level editor: edits of a spawned scene, each undoable.

pub mod history;

pub use history::{EntityParts, History};
