//! Whether the window is mapped on X11: some tiling window managers unmap windows on
//! another workspace without setting the EWMH hidden state, and winit reports neither
//! (its `is_visible` is only what the program itself asked for), so the game asks the
//! X server.

use winit::raw_window_handle::{HasWindowHandle, RawWindowHandle};
use winit::window::Window;

/// A connection of our own to the X server and the window to ask about; `None` off
/// X11 (Wayland has no unmapped state a client sees: its compositor stops frame
/// callbacks instead).
pub(super) struct MapState(Option<(x11rb::xcb_ffi::XCBConnection, u32)>);

impl MapState {
    /// Asks about `window`'s X11 window, if it has one.
    pub(super) fn new(window: &Window) -> Self {
        let id = match window.window_handle().map(|h| h.as_raw()) {
            Ok(RawWindowHandle::Xlib(h)) => u32::try_from(h.window).ok(),
            Ok(RawWindowHandle::Xcb(h)) => Some(h.window.get()),
            _ => None,
        };
        let connection = id.and_then(|id| match x11rb::xcb_ffi::XCBConnection::connect(None) {
            Ok((connection, _)) => Some((connection, id)),
            Err(e) => {
                log::debug!("cannot ask X11 whether the window is mapped: {e}");
                None
            }
        });
        Self(connection)
    }

    /// Whether the window is known not to be viewable (unmapped, or inside an unmapped
    /// parent); `false` when that cannot be asked. One X11 round trip.
    pub(super) fn unmapped(&self) -> bool {
        use x11rb::protocol::xproto::{ConnectionExt, MapState as Map};
        let Some((connection, id)) = &self.0 else {
            return false;
        };
        match connection.get_window_attributes(*id).map(|c| c.reply()) {
            Ok(Ok(attributes)) => attributes.map_state != Map::VIEWABLE,
            // Gone (destroyed from outside): winit's Destroyed event handles that.
            _ => false,
        }
    }
}
