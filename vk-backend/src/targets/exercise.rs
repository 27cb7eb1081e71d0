//! Scripted window changes for the swapchain tests of the window programs (`coal view
//! --exercise`, `coal edit --exercise`): resizes, minimises and restores at given frames, and
//! resizes between an image's acquire and its present that the swapchain hears of only from
//! the surface (acquire or present reporting it suboptimal or out of date).

use super::Swapchain;
use crate::error::VkResult;
use std::time::Duration;

/// A change to the window.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WindowChange {
    /// At the start of a frame, the window is resized and the swapchain told, as a window
    /// system's resize event would tell it.
    Resize(u32, u32),
    /// At the start of a frame, the window is minimised and the swapchain told it has no
    /// area (what Windows and Wayland report; X11 without a window manager ignores the request
    /// and never reports a zero size).
    Minimise,
    /// Between the acquire and the present of a frame, the window is resized and the
    /// swapchain not told, not even by the window's resize event (as if that came late): the
    /// present goes to a surface of another size, and the swapchain learns of it from the
    /// surface alone.
    ResizeBeforePresent(u32, u32),
}

impl WindowChange {
    /// The size the swapchain is told at the start of a frame: (0, 0) for a minimise.
    pub fn swapchain_size(self) -> (u32, u32) {
        match self {
            WindowChange::Resize(w, h) | WindowChange::ResizeBeforePresent(w, h) => (w, h),
            WindowChange::Minimise => (0, 0),
        }
    }

    /// Makes a frame-start change: `window` asks the window system for the new inner size
    /// (`None`: minimise, `Some`: restore at that size), and the swapchain is told.
    pub fn apply(self, swapchain: &mut Swapchain, window: impl FnOnce(Option<(u32, u32)>)) {
        let size = self.swapchain_size();
        window((self != WindowChange::Minimise).then_some(size));
        // X11 without a window manager ignores iconify requests and never reports a zero size:
        // the swapchain is told 0x0 as Windows and Wayland tell it on minimise, so the
        // zero-extent path runs the same code it runs there.
        swapchain.resize(size.0, size.1);
    }
}

/// For a [`WindowChange::ResizeBeforePresent`]: after `window` has asked the window system for
/// `size`, waits (up to a second) for the surface to report it, so that the present goes to a
/// surface whose size changed under the acquired image. The swapchain is not told.
pub fn resize_before_present(
    swapchain: &Swapchain,
    size: (u32, u32),
    window: impl FnOnce((u32, u32)),
) -> VkResult<()> {
    window(size);
    swapchain.wait_for_surface_size(size.0, size.1, Duration::from_secs(1))?;
    Ok(())
}

/// One step of a script: at frame `at` (counting every frame begun, presented or skipped),
/// make `change`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ExerciseStep {
    /// The frame the step happens at.
    pub at: u32,
    /// What happens to the window.
    pub change: WindowChange,
}

/// The steps of a script, in frame order.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ExerciseScript(pub Vec<ExerciseStep>);

/// A script being run: hands out each step once, at its frame and its moment in the frame.
#[derive(Clone, Debug, Default)]
pub struct Exercise {
    steps: Vec<ExerciseStep>,
    next: usize,
    /// The size of the last late resize, until the window's event for it has been withheld.
    unannounced: Option<(u32, u32)>,
}

impl Exercise {
    /// Starts `script` at its first step.
    pub fn new(script: &ExerciseScript) -> Exercise {
        Exercise { steps: script.0.clone(), next: 0, unannounced: None }
    }

    /// The change to make at the start of frame `frame`, if one is due now.
    pub fn at_frame_start(&mut self, frame: u32) -> Option<WindowChange> {
        let change = self.take(frame, |c| !matches!(c, WindowChange::ResizeBeforePresent(..)))?;
        self.unannounced = None;
        Some(change)
    }

    /// The size to resize the window to between this frame's acquire and present, if due.
    pub fn before_present(&mut self, frame: u32) -> Option<(u32, u32)> {
        let change = self.take(frame, |c| matches!(c, WindowChange::ResizeBeforePresent(..)))?;
        self.unannounced = Some(change.swapchain_size());
        self.unannounced
    }

    /// Whether the window's resize event to `size` must not reach the swapchain: it is the
    /// one a late resize caused (withheld once).
    pub fn withholds_resize(&mut self, size: (u32, u32)) -> bool {
        let withheld = self.unannounced == Some(size);
        if withheld {
            self.unannounced = None;
        }
        withheld
    }

    fn take(&mut self, frame: u32, moment: impl Fn(WindowChange) -> bool) -> Option<WindowChange> {
        let step = self.steps.get(self.next).filter(|s| s.at <= frame && moment(s.change))?;
        self.next += 1;
        Some(step.change)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_step_comes_once_at_its_frame_and_moment() {
        let script = ExerciseScript(vec![
            ExerciseStep { at: 2, change: WindowChange::Resize(64, 64) },
            ExerciseStep { at: 3, change: WindowChange::ResizeBeforePresent(80, 60) },
            ExerciseStep { at: 4, change: WindowChange::Minimise },
        ]);
        let mut exercise = Exercise::new(&script);
        assert_eq!(exercise.at_frame_start(1), None);
        assert_eq!(exercise.at_frame_start(2), Some(WindowChange::Resize(64, 64)));
        assert_eq!(exercise.at_frame_start(2), None);
        assert_eq!(exercise.at_frame_start(3), None, "a late step waits for its moment");
        assert_eq!(exercise.before_present(3), Some((80, 60)));
        assert_eq!(exercise.before_present(4), None);
        assert!(!exercise.withholds_resize((64, 64)), "only the late resize's event is withheld");
        assert!(exercise.withholds_resize((80, 60)));
        assert!(!exercise.withholds_resize((80, 60)), "once");
        // A skipped frame (nothing presented) leaves a due step to the next frame's start.
        assert_eq!(exercise.at_frame_start(5), Some(WindowChange::Minimise));
        assert_eq!(WindowChange::Minimise.swapchain_size(), (0, 0));
    }
}
