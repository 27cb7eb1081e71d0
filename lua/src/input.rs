//! The input snapshot the host's owner passes in each frame, as scripts read it.

/// Keys and mouse for one frame. Key and button names are lowercase ASCII and compared without
/// case: letters `"a"`..`"z"`, digits `"0"`..`"9"`, `"space"`, `"enter"`, `"escape"`, `"tab"`,
/// `"backspace"`, `"shift"`, `"ctrl"`, `"alt"`, `"left"`, `"right"`, `"up"`, `"down"`,
/// `"f1"`..`"f12"`; mouse buttons `"left"`, `"right"`, `"middle"`. A windowing layer maps its
/// key codes to these names; any other name simply never reads as held.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Input {
    /// Keys held down now.
    pub keys_down: Vec<String>,
    /// Keys that went down since the previous frame.
    pub keys_pressed: Vec<String>,
    /// Keys that went up since the previous frame.
    pub keys_released: Vec<String>,
    /// Cursor position in window pixels, origin top-left.
    pub mouse_position: [f32; 2],
    /// Cursor movement since the previous frame, in pixels.
    pub mouse_delta: [f32; 2],
    /// Mouse buttons held down now.
    pub buttons_down: Vec<String>,
    /// Mouse buttons that went down since the previous frame.
    pub buttons_pressed: Vec<String>,
    /// Wheel movement since the previous frame (lines; positive away from the user).
    pub scroll: f32,
}

impl Input {
    /// This input with `key` held (and pressed this frame): for tests and replays.
    pub fn with_key(mut self, key: &str) -> Input {
        self.keys_down.push(key.to_ascii_lowercase());
        self.keys_pressed.push(key.to_ascii_lowercase());
        self
    }
}

/// Whether `names` holds `name`, ignoring ASCII case.
pub(crate) fn holds(names: &[String], name: &str) -> bool {
    names.iter().any(|n| n.eq_ignore_ascii_case(name))
}
