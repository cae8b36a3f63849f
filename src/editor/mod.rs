//! The level editor: select what is under the cursor, change it, undo and redo.

pub mod edit;
pub mod history;
pub mod pick;

pub use edit::{NewEntity, Selection};
pub use history::{EntityParts, History};
pub use pick::{Picker, Ray};
